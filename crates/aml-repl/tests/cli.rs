//! The real `aml` binary against golden files: each `cli/NAME.aml` is run as its first line
//! says (`-- aml run`, `-- aml check`, or `-- aml [OPTIONS] < stdin` to pipe it into the REPL) and its
//! exit status, standard output and standard error are compared with `cli/NAME.golden`.
//! Regenerate with `UPDATE_GOLDEN=1`. Stopping a runaway program (time limit, Ctrl-C) is
//! tested by the functions below.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn aml() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_aml"));
    command.env("NO_COLOR", "1").current_dir(cli_dir());
    command
}

fn cli_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join("cli")
}

/// Runs aml with `text` piped into its standard input (the REPL, reading it as a stream).
fn piped(args: &[String], text: &str) -> std::process::Output {
    let mut child = aml()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start aml: {e}"));
    if let Some(mut stdin) = child.stdin.take() {
        let _ = stdin.write_all(text.as_bytes());
    }
    child.wait_with_output().unwrap_or_else(|e| panic!("aml failed: {e}"))
}

fn run_case(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let first = text.lines().next().unwrap_or("");
    let (shown, output) = if let Some(options) = first.strip_prefix("-- aml").and_then(|f| f.strip_suffix("< stdin")) {
        let args: Vec<String> = options.split_whitespace().map(String::from).collect();
        (format!("aml {}< stdin", args.iter().map(|a| format!("{a} ")).collect::<String>()), piped(&args, &text))
    } else {
        let args: Vec<String> = first.trim_start_matches("-- aml").split_whitespace().map(String::from).collect();
        let args: Vec<String> = args.into_iter().map(|a| if a == "FILE" { name.clone() } else { a }).collect();
        let output = aml().args(&args).output().unwrap_or_else(|e| panic!("cannot run aml: {e}"));
        (format!("aml {}", args.join(" ")), output)
    };
    format!(
        "$ {shown}\nexit: {}\n--- stdout\n{}--- stderr\n{}",
        output.status.code().map_or("signal".to_string(), |c| c.to_string()),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

#[test]
fn golden_cli_cases() {
    let mut golden = aml_golden::Golden::new("cargo test -p aml-repl --test cli");
    for case in aml_golden::cases(&cli_dir(), "aml") {
        golden.check(&case.with_extension("golden"), &run_case(&case));
    }
    golden.finish(10);
}

fn runaway_program() -> PathBuf {
    let path = std::env::temp_dir().join(format!("aml-runaway-{}.aml", std::process::id()));
    std::fs::write(&path, "X = 0;\nWHILE 1 DO X = X + 1;\n").unwrap_or_else(|e| panic!("cannot write: {e}"));
    path
}

#[test]
fn max_time_stops_a_runaway_loop_with_status_4() {
    let path = runaway_program();
    let start = Instant::now();
    let output = aml().arg("run").arg(&path).arg("--max-time").arg("0.3").output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(output.status.code(), Some(4), "stderr: {}", String::from_utf8_lossy(&output.stderr));
    assert!(String::from_utf8_lossy(&output.stderr).contains("[TIMEOUT]"));
    // Generous: this only guards against the limit being ignored.
    assert!(start.elapsed() < Duration::from_secs(30));
}

#[test]
fn ctrl_c_stops_a_runaway_loop_with_status_130() {
    let path = runaway_program();
    let child = aml().arg("run").arg(&path).stderr(Stdio::piped()).spawn().unwrap_or_else(|e| panic!("{e}"));
    std::thread::sleep(Duration::from_millis(300));
    let status = Command::new("kill").arg("-INT").arg(child.id().to_string()).status();
    assert!(status.is_ok_and(|s| s.success()));
    let output = child.wait_with_output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(output.status.code(), Some(130), "stderr: {}", String::from_utf8_lossy(&output.stderr));
    assert!(String::from_utf8_lossy(&output.stderr).contains("[INTERRUPT]"));
}

#[test]
fn a_missing_file_is_a_clear_error() {
    let output = aml().args(["run", "no-such-file.aml"]).output().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("cannot read no-such-file.aml"));
}

/// Chains of operators and of calls long enough to overflow the stack of every pass over the
/// tree (12,450 operands did, in `run`, `check` and piped input, even with a syntax error
/// elsewhere in the file) are a syntax error with exit status 2.
#[test]
fn a_very_long_chain_is_a_syntax_error_not_a_stack_overflow() {
    let dir = std::env::temp_dir().join(format!("aml-cli-chains-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let terms = |op: &str| vec!["1"; 20_000].join(op);
    let programs = [
        format!("X = {};", terms(" + ")),
        format!("X = {};", terms(" OR ")),
        format!("X = {};", terms(" | ")),
        format!("X = <1>; Y = X{};", "(1)".repeat(20_000)),
        format!("X = {};\nY = ;", terms(" * ")),
    ];
    for (n, program) in programs.iter().enumerate() {
        let path = dir.join(format!("chain{n}.aml"));
        std::fs::write(&path, program).unwrap_or_else(|e| panic!("{e}"));
        let file = path.to_string_lossy().into_owned();
        for args in [vec!["run", file.as_str()], vec!["check", file.as_str()]] {
            let output = aml().args(&args).output().unwrap_or_else(|e| panic!("{e}"));
            let stderr = String::from_utf8_lossy(&output.stderr);
            assert_eq!(output.status.code(), Some(2), "aml {args:?} of program {n}: {stderr}");
            assert!(stderr.contains("expression too deep (more than 400 levels"), "{stderr}");
        }
        let output = piped(&[], program);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "piped program {n}: {stderr}");
        assert!(stderr.contains("expression too deep"), "{stderr}");
    }
}

/// Runs aml with `args` (and standard input from `stdin`, if given), killing it after 30 s:
/// its exit status and standard error, `None` when it had to be killed.
fn run_bounded(args: &[&str], stdin: Option<&Path>) -> Option<(Option<i32>, String)> {
    let mut command = aml();
    command.args(args).stdout(Stdio::null()).stderr(Stdio::piped());
    if let Some(path) = stdin {
        command.stdin(std::fs::File::open(path).unwrap_or_else(|e| panic!("{e}")));
    }
    let mut child = command.spawn().unwrap_or_else(|e| panic!("cannot run aml: {e}"));
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(30) {
        if let Ok(Some(status)) = child.try_wait() {
            let mut stderr = String::new();
            if let Some(mut pipe) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut pipe, &mut stderr);
            }
            return Some((status.code(), stderr));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    None
}

/// Every file aml reads refuses what is not a regular file: `/dev/zero` as the program, the
/// robot, the world, a world's base, a companion's URDF, a trace to replay or plot, or piped
/// input never ended and ate the memory.
#[test]
fn dev_zero_is_refused_wherever_a_file_is_read() {
    let dir = std::env::temp_dir().join(format!("aml-cli-zero-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let program = dir.join("still.aml");
    std::fs::write(&program, "DELAY(0.01);\n").unwrap_or_else(|e| panic!("{e}"));
    let world = dir.join("world.toml");
    std::fs::write(&world, "base = \"/dev/zero\"\n").unwrap_or_else(|e| panic!("{e}"));
    let companion = dir.join("robot.toml");
    std::fs::write(&companion, "urdf = \"/dev/zero\"\n").unwrap_or_else(|e| panic!("{e}"));
    let (program, world, companion) = (program.to_string_lossy(), world.to_string_lossy(), companion.to_string_lossy());
    let cases: Vec<Vec<&str>> = vec![
        vec!["run", "/dev/zero"],
        vec!["check", "/dev/zero"],
        vec!["run", "--robot", "/dev/zero", &program],
        vec!["run", "--world", "/dev/zero", &program],
        vec!["run", "--world", &world, &program],
        vec!["run", "--robot", &companion, &program],
        vec!["replay", "/dev/zero"],
        vec!["plot", "/dev/zero", "--out", "/dev/null"],
    ];
    for args in &cases {
        let Some((code, stderr)) = run_bounded(args, None) else { panic!("aml {args:?} did not end in 30 s") };
        assert_eq!(code, Some(2), "aml {args:?}: {stderr}");
        assert!(stderr.contains("cannot read /dev/zero: it is not a regular file"), "aml {args:?}: {stderr}");
    }
    let Some((code, stderr)) = run_bounded(&[], Some(Path::new("/dev/zero"))) else {
        panic!("piped /dev/zero did not end in 30 s")
    };
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.contains("a line of the input is longer than 16 MiB"), "{stderr}");
}

/// Pipes `entries` into the REPL; returns its exit status, standard output and error.
fn repl(entries: &str) -> (Option<i32>, String, String) {
    let output = piped(&[], entries);
    let text = |bytes: &[u8]| String::from_utf8_lossy(bytes).into_owned();
    (output.status.code(), text(&output.stdout), text(&output.stderr))
}

/// Points taught at the REPL and saved (`:teach`, `:save`) are AML that `aml run FILE
/// PROGRAM` loads: the taught tool frame and joint positions are where the robot is when the
/// same move is made again, to 0.00001. `:save` replaces its own file, but not another one
/// unless told to (`--force`).
#[test]
fn taught_points_saved_load_into_a_run() {
    let dir = std::env::temp_dir().join(format!("aml-cli-teach-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
    let points = dir.join("points.aml");
    let _ = std::fs::remove_file(&points);
    let teach = format!(
        "MOVE(<JX, JY, JZ, JYAW, JPITCH>, <12, 8, 18, 30, -20>);\n:teach P\n:teach Q joints\n:save {0}\n:save {0}\n",
        points.display()
    );
    let (code, stdout, stderr) = repl(&teach);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(stdout.contains(&format!("saved 2 points to {}", points.display())), "{stdout}");
    let saved = std::fs::read_to_string(&points).unwrap_or_else(|e| panic!("{e}"));
    assert!(saved.starts_with("-- Points taught with aml's :teach, robot rs1, world RS-1 workcell"), "{saved}");
    let check = dir.join("check.aml");
    std::fs::write(
        &check,
        "MOVE(<JX, JY, JZ, JYAW, JPITCH>, <12, 8, 18, 30, -20>);\n\
         ASSERT_NEAR(QFRAME(), P, 0.00001);\nASSERT_NEAR(QPOSITION(), Q, 0.00001);\nDISPLAY('same');\n",
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let output = aml().arg("run").arg(&points).arg(&check).output().unwrap_or_else(|e| panic!("{e}"));
    let shown = String::from_utf8_lossy(&output.stdout).into_owned() + &String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(0), "{shown}\n{saved}");
    assert!(shown.contains("same"), "{shown}");

    // Not over a file :save did not write, unless forced.
    let other = dir.join("notes.txt");
    std::fs::write(&other, "my notes\n").unwrap_or_else(|e| panic!("{e}"));
    let (code, _, stderr) = repl(&format!(":teach P\n:save {}\n", other.display()));
    assert_eq!(code, Some(3), "{stderr}");
    assert!(stderr.contains("exists and was not written by :save; :save --force"), "{stderr}");
    assert_eq!(std::fs::read_to_string(&other).unwrap_or_default(), "my notes\n");
    let (code, _, stderr) = repl(&format!(":teach P\n:save --force {}\n", other.display()));
    assert_eq!(code, Some(0), "{stderr}");
    assert!(std::fs::read_to_string(&other).unwrap_or_default().contains("P = <<"));
}
