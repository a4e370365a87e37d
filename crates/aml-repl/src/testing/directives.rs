//! The `--!` directives of test files, and the cases they make: one per test and variant
//! (worlds, seeds, jitter offsets).

use aml_core::diagnostics::ErrorKind;
use aml_core::eval::Lang;
use aml_core::syntax::{self, ast::StmtKind};
use aml_sim::session::Role;
use std::path::{Path, PathBuf};

/// The settings a test runs with.
#[derive(Clone, Debug, Default)]
pub(super) struct Settings {
    pub(super) robot: Option<PathBuf>,
    pub(super) world: Option<PathBuf>,
    pub(super) seed: u64,
    pub(super) worlds: Option<Vec<PathBuf>>,
    pub(super) seeds: Option<Vec<u64>>,
    pub(super) jitter: Option<Jitter>,
    pub(super) expect: Option<(ErrorKind, String)>,
    pub(super) timeout: Option<f64>,
}

#[derive(Clone, Debug)]
pub(super) struct Jitter {
    pub(super) objects: Vec<String>,
    pub(super) radius_in: f64,
    pub(super) count: usize,
}

/// One run of one test in one variant.
#[derive(Clone, Debug)]
pub(super) struct Case {
    pub(super) file: PathBuf,
    pub(super) test: String,
    pub(super) variant: String,
    pub(super) robot: Option<PathBuf>,
    pub(super) world: Option<PathBuf>,
    pub(super) seed: u64,
    /// The offset (in) that the jitter moves its objects by, and which objects.
    pub(super) shift: Option<(Vec<String>, [f64; 2])>,
    pub(super) expect: Option<(ErrorKind, String)>,
    pub(super) timeout: f64,
    pub(super) loads: Vec<(PathBuf, Role)>,
    /// A problem found before running (the file or a directive), reported as an error.
    pub(super) problem: Option<String>,
}

impl Case {
    pub(super) fn title(&self) -> String {
        if self.variant.is_empty() { self.test.clone() } else { format!("{} [{}]", self.test, self.variant) }
    }

    /// The name of its trace file: the file's stem, the test, the variant.
    pub(super) fn trace_name(&self) -> String {
        let stem = self.file.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        let raw = if self.variant.is_empty() {
            format!("{stem}-{}", self.test)
        } else {
            format!("{stem}-{}-{}", self.test, self.variant)
        };
        let clean: String = raw
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' { c } else { '_' })
            .collect();
        format!("{clean}.mcap")
    }
}

pub(crate) fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let mut seeds = Vec::new();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        if let Some((low, high)) = part.split_once("..") {
            let (low, high): (u64, u64) = (
                low.trim().parse().map_err(|_| format!("'{part}' is not a range of seeds like 1..5"))?,
                high.trim().parse().map_err(|_| format!("'{part}' is not a range of seeds like 1..5"))?,
            );
            if high < low || high - low > 10_000 {
                return Err(format!("'{part}' is not a range of at most 10000 seeds"));
            }
            seeds.extend(low..=high);
        } else {
            seeds.push(part.parse().map_err(|_| format!("'{part}' is not a seed (a whole number of 0 or more)"))?);
        }
    }
    if seeds.is_empty() {
        return Err("seeds: needs at least one seed".to_string());
    }
    Ok(seeds)
}

pub(super) fn resolve(dir: &Path, text: &str) -> PathBuf {
    if text == "workcell" { PathBuf::from("workcell") } else { dir.join(text) }
}

/// Applies one directive to `settings` (or records a `load`).
pub(super) fn apply(
    settings: &mut Settings,
    loads: Option<&mut Vec<(PathBuf, Role)>>,
    dir: &Path,
    key: &str,
    value: &str,
) -> Result<(), String> {
    match key {
        "robot" => settings.robot = Some(dir.join(value)),
        "world" => settings.world = Some(resolve(dir, value)),
        "seed" => {
            settings.seed = value.parse().map_err(|_| format!("seed: '{value}' is not a whole number of 0 or more"))?
        }
        "worlds" => {
            let worlds: Vec<PathBuf> =
                value.split(',').map(str::trim).filter(|w| !w.is_empty()).map(|w| resolve(dir, w)).collect();
            if worlds.is_empty() {
                return Err("worlds: needs at least one world file".to_string());
            }
            settings.worlds = Some(worlds);
        }
        "seeds" => settings.seeds = Some(parse_seeds(value)?),
        "jitter" => {
            let usage =
                || format!("jitter: '{value}' is not OBJECT[,OBJECT...] RADIUS_IN COUNT (like 'bolt,feeder 0.5 5')");
            let parts: Vec<&str> = value.split_whitespace().collect();
            let [objects, radius, count] = parts[..] else { return Err(usage()) };
            let radius_in: f64 = radius.parse().map_err(|_| usage())?;
            let count: usize = count.parse().map_err(|_| usage())?;
            if !(radius_in.is_finite() && radius_in >= 0.0) || count == 0 || count > 10_000 {
                return Err(usage());
            }
            let objects = objects.split(',').filter(|o| !o.is_empty()).map(str::to_string).collect();
            settings.jitter = Some(Jitter { objects, radius_in, count });
        }
        "expect" => {
            let (kind, text) = value.split_once(char::is_whitespace).unwrap_or((value, ""));
            let kind = ErrorKind::from_code(kind)
                .ok_or_else(|| format!("expect: '{kind}' is not an error kind (ABORT, COLLISION, LIMIT, ...)"))?;
            settings.expect = Some((kind, text.trim().to_string()));
        }
        "timeout" => {
            let seconds: f64 = value.parse().map_err(|_| format!("timeout: '{value}' is not a number of seconds"))?;
            if !(seconds.is_finite() && seconds > 0.0) {
                return Err(format!("timeout: '{value}' is not a number of seconds above 0"));
            }
            settings.timeout = Some(seconds);
        }
        "load" | "run" => match loads {
            Some(loads) => loads.push((dir.join(value), if key == "load" { Role::Library } else { Role::Program })),
            None => return Err(format!("{key}: belongs in the file's header, not above one test")),
        },
        other => {
            return Err(format!(
                "unknown directive '{other}' (robot, world, seed, worlds, seeds, jitter, load, run, expect, timeout)"
            ));
        }
    }
    Ok(())
}

/// A `--! key: value` line (in AL, a comment `{! key: value }`).
pub(super) fn directive(line: &str) -> Option<(String, String)> {
    let line = line.trim();
    let rest = match line.strip_prefix("{!") {
        Some(al) => al.strip_suffix('}')?,
        None => line.strip_prefix("--!")?,
    };
    let (key, value) = rest.split_once(':')?;
    Some((key.trim().to_ascii_lowercase(), value.trim().to_string()))
}

/// What the runner needs of a test file's text: where its first statement starts, its tests
/// (`TEST_` subroutines; in AL, procedures) and where each starts, or its syntax errors.
pub(super) struct Outline {
    pub(super) first_code: Option<u32>,
    pub(super) tests: Vec<(String, u32)>,
    pub(super) errors: Vec<aml_core::SyntaxError>,
}

/// The outline of a test file in its language. An AL file's procedures may be in its
/// outermost blocks.
pub(super) fn outline(text: &str, lang: Lang) -> Outline {
    use aml_core::al::ast::{AlStmt, AlStmtKind};
    fn al_tests(stmts: &[AlStmt], tests: &mut Vec<(String, u32)>) {
        for s in stmts {
            match &s.kind {
                AlStmtKind::Procedure { name, .. } if name.name.starts_with("TEST_") => {
                    tests.push((name.name.clone(), s.span.start))
                }
                AlStmtKind::Block { body, .. } => al_tests(body, tests),
                _ => {}
            }
        }
    }
    match lang {
        Lang::Aml => {
            let parsed = syntax::parse(text);
            let tests = parsed
                .program
                .stmts
                .iter()
                .filter_map(|s| match &s.kind {
                    StmtKind::Subr { name, .. } if name.name.starts_with("TEST_") => {
                        Some((name.name.clone(), s.span.start))
                    }
                    _ => None,
                })
                .collect();
            Outline { first_code: parsed.program.stmts.first().map(|s| s.span.start), tests, errors: parsed.errors }
        }
        Lang::Al => {
            let parsed = aml_core::al::parse_al(text);
            let mut tests = Vec::new();
            al_tests(&parsed.stmts, &mut tests);
            Outline { first_code: parsed.stmts.first().map(|s| s.span.start), tests, errors: parsed.errors }
        }
    }
}

/// The cases of one test file.
pub(super) fn cases_of(file: &Path, defaults: &Settings, max_time: f64) -> Vec<Case> {
    let problem_case = |problem: String| Case {
        file: file.to_path_buf(),
        test: "(file)".to_string(),
        variant: String::new(),
        robot: None,
        world: None,
        seed: 0,
        shift: None,
        expect: None,
        timeout: max_time,
        loads: Vec::new(),
        problem: Some(problem),
    };
    let text = match aml_sim::files::read_text(file, aml_sim::files::FileKind::Text) {
        Ok(text) => text,
        Err(err) => return vec![problem_case(format!("cannot read {}: {err}", file.display()))],
    };
    let dir = file.parent().unwrap_or(Path::new("."));
    let outline = outline(&text, Lang::of_path(file));
    if !outline.errors.is_empty() {
        // Its tests and directives cannot be told apart from what does not parse: the syntax
        // errors are the file's problem (as `aml check` shows them).
        let mut sources = aml_core::source::SourceMap::default();
        let id = sources.add(file.display().to_string(), text.as_str());
        let shown: String = outline
            .errors
            .iter()
            .take(3)
            .map(|e| aml_core::diagnostics::Diagnostic::syntax(id, e).render(&sources, false))
            .collect();
        let more = outline.errors.len().saturating_sub(3);
        let more = if more > 0 { format!("and {more} more syntax errors\n") } else { String::new() };
        return vec![problem_case(format!("{} does not parse:\n{shown}{more}", file.display()))];
    }
    let lines: Vec<&str> = text.lines().collect();
    let line_of = |offset: u32| text[..(offset as usize).min(text.len())].matches('\n').count();
    let first_code = outline.first_code.map_or(lines.len(), line_of);
    let mut file_settings = defaults.clone();
    let mut loads = Vec::new();
    for (number, line) in lines.iter().enumerate().take(first_code) {
        if let Some((key, value)) = directive(line)
            && let Err(problem) = apply(&mut file_settings, Some(&mut loads), dir, &key, &value)
        {
            return vec![problem_case(format!("{}:{}: {problem}", file.display(), number + 1))];
        }
    }
    // Directive lines that belong to the file's head or to a test; any other is a mistake
    // (a directive above a helper, or cut off from its test by a blank line).
    let mut placed: std::collections::BTreeSet<usize> = (0..first_code).collect();
    let mut cases = Vec::new();
    for (test, start) in &outline.tests {
        let mut settings = file_settings.clone();
        let subr_line = line_of(*start);
        let mut block = Vec::new();
        for number in (0..subr_line).rev() {
            let line = lines[number].trim_start();
            if !(line.starts_with("--") || line.starts_with('{')) || number < first_code {
                break;
            }
            block.push(number);
        }
        placed.extend(&block);
        let mut problem = None;
        for &number in block.iter().rev() {
            if let Some((key, value)) = directive(lines[number])
                && let Err(p) = apply(&mut settings, None, dir, &key, &value)
            {
                problem = Some(format!("{}:{}: {p}", file.display(), number + 1));
            }
        }
        let worlds: Vec<Option<PathBuf>> = match &settings.worlds {
            Some(worlds) => worlds.iter().cloned().map(Some).collect(),
            None => vec![settings.world.clone()],
        };
        let seeds: Vec<u64> = settings.seeds.clone().unwrap_or_else(|| vec![settings.seed]);
        let shifts: Vec<Option<(Vec<String>, [f64; 2])>> = match &settings.jitter {
            None => vec![None],
            Some(jitter) => {
                (0..jitter.count).map(|n| Some((jitter.objects.clone(), shift(test, n, jitter.radius_in)))).collect()
            }
        };
        for world in &worlds {
            for &seed in &seeds {
                for (n, shift) in shifts.iter().enumerate() {
                    let mut variant = Vec::new();
                    if settings.worlds.is_some() {
                        let shown = world.as_ref().map_or("workcell".to_string(), |w| {
                            w.file_name().map_or(w.display().to_string(), |f| f.to_string_lossy().to_string())
                        });
                        variant.push(format!("world={shown}"));
                    }
                    if settings.seeds.is_some() {
                        variant.push(format!("seed={seed}"));
                    }
                    if let Some((_, [dx, dy])) = shift {
                        variant.push(format!("jitter {}: {dx:+.3}, {dy:+.3}", n + 1));
                    }
                    cases.push(Case {
                        file: file.to_path_buf(),
                        test: test.clone(),
                        variant: variant.join(" "),
                        robot: settings.robot.clone(),
                        world: world.clone(),
                        seed,
                        shift: shift.clone(),
                        expect: settings.expect.clone(),
                        timeout: settings.timeout.unwrap_or(max_time),
                        loads: loads.clone(),
                        problem: problem.clone(),
                    });
                }
            }
        }
    }
    if cases.is_empty() {
        return vec![problem_case(format!("{} has no TEST_ subroutines", file.display()))];
    }
    if let Some(stray) = (0..lines.len()).find(|n| !placed.contains(n) && directive(lines[*n]).is_some()) {
        return vec![problem_case(format!(
            "{}:{}: a directive belongs in the file's head or in the comment block right above a TEST_ subroutine",
            file.display(),
            stray + 1
        ))];
    }
    cases
}

/// The `n`th jitter offset of a test (in): a deterministic draw from the test's name, so
/// every run and every machine tries the same worlds.
pub(super) fn shift(test: &str, n: usize, radius_in: f64) -> [f64; 2] {
    aml_sim::sweep::jitter_offset(test, n, radius_in)
}
