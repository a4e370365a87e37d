//! The `aml` command: parses arguments, runs the chosen subcommand, and maps its outcome to
//! the exit status of PRODUCT.md (0 success, 1 `ABORT`, 2 syntax error, 3 runtime error,
//! 4 time limit, 130 interrupted).

mod host;
mod plan;
mod plot;
mod repl;
mod replay;
mod run;
mod sweep;
mod testing;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// A robot programming shell in the tradition of IBM's AML.
#[derive(Parser, Debug)]
#[command(name = "aml", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    cell: CellArgs,
    #[command(flatten)]
    view: ViewArgs,
    /// How traces and the live view encode their messages: protobuf (the default: a fifth
    /// smaller) or json (readable with any text tool). `aml replay` and `aml plot` read
    /// either.
    #[arg(long, value_name = "ENCODING", global = true, value_parser = ["protobuf", "json"])]
    trace_encoding: Option<String>,
    /// How often traces and the live view give the moving frames' poses on /tf, in Hz
    /// (default 100: every tenth tick; 1000 for every tick), and at every event and the end.
    /// /joints and /sensors are every tick whatever it is.
    #[arg(long, value_name = "HZ", global = true, allow_negative_numbers = true)]
    tf_rate: Option<f64>,
    /// The language of the programs: aml or al (default: by each file's extension, `.al`
    /// being AL; AML at the REPL, where `:lang` changes it).
    #[arg(long, value_name = "LANG", global = true, value_parser = ["aml", "al"])]
    lang: Option<String>,
}

/// How a run is watched: a live view and the pace of simulated time.
#[derive(clap::Args, Debug, Clone, Default)]
struct ViewArgs {
    /// Serve a live view to the Foxglove app over its WebSocket protocol, on HOST:PORT
    /// (`--live=HOST:PORT`; default 127.0.0.1:8765).
    #[arg(long, value_name = "HOST:PORT", global = true, num_args = 0..=1, require_equals = true,
          default_missing_value = aml_sim::trace::live::DEFAULT_ADDRESS)]
    live: Option<String>,
    /// Run simulated time at R times real time (1: real time), or `max` (as fast as it goes).
    /// Default: max, or with --live real time at the REPL.
    #[arg(long, value_name = "R", global = true)]
    pace: Option<String>,
}

/// The robot and world a program runs on.
#[derive(clap::Args, Debug, Clone, Default)]
struct CellArgs {
    /// The robot: a URDF, or a companion .toml naming one (default: the built-in RS-1).
    #[arg(long, value_name = "FILE", global = true)]
    robot: Option<PathBuf>,
    /// The world file (default: the built-in RS-1 workcell).
    #[arg(long, value_name = "FILE", global = true)]
    world: Option<PathBuf>,
    /// Seed for sensor noise, where the robot's description sets any (default 0).
    #[arg(long, value_name = "N", global = true)]
    seed: Option<u64>,
}

impl CellArgs {
    /// Refuses a cell for a command that runs nothing on one (`replay`, `plot`): the trace
    /// holds the robot, world and seed it was recorded with.
    fn refused_by(&self, command: &str) -> Option<String> {
        let given: Vec<&str> =
            [("--robot", self.robot.is_some()), ("--world", self.world.is_some()), ("--seed", self.seed.is_some())]
                .into_iter()
                .filter_map(|(flag, set)| set.then_some(flag))
                .collect();
        (!given.is_empty()).then(|| {
            format!(
                "aml {command} takes no {}: the trace holds the robot, world and seed it was recorded with",
                given.join(", ")
            )
        })
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run an AML (or AL) program. Several files run in order in one session, as if loaded
    /// one after the other: a library of subroutines, then the program that uses them.
    Run {
        /// The program file(s).
        #[arg(required = true, num_args = 1..)]
        files: Vec<PathBuf>,
        /// Stop the program after this many seconds of wall time (exit status 4).
        #[arg(long, value_name = "SECONDS")]
        max_time: Option<f64>,
        /// Record the run to this MCAP trace (see `aml replay`).
        #[arg(long, value_name = "FILE")]
        trace: Option<PathBuf>,
    },
    /// Move through a recorded run: the summary, then commands (type help) to step by
    /// statement or jump to a time, a line, a monitor trip or the error.
    Replay {
        /// The trace (an MCAP file from `aml run --trace`).
        file: PathBuf,
        /// Answer in JSON, one object per answer.
        #[arg(long)]
        json: bool,
        /// Show the point at this simulated time (s), and stop.
        #[arg(long, value_name = "SECONDS")]
        at: Option<f64>,
        /// Show the first statement on this line, and stop.
        #[arg(long, value_name = "N")]
        line: Option<u32>,
        /// Show monitor trip N (the first when no N is given), and stop.
        #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "1")]
        trip: Option<usize>,
        /// Show the error that ended the run, and stop.
        #[arg(long)]
        error: bool,
    },
    /// Plot channels of a trace against time, with statements and monitor trips marked.
    Plot {
        /// The trace (an MCAP file from `aml run --trace`).
        file: PathBuf,
        /// The PNG to write.
        #[arg(long, value_name = "PNG")]
        out: PathBuf,
        /// A joint or sensor to plot (by name; repeat for more). Default: the joints that
        /// moved and the sensors that read anything.
        #[arg(long = "channel", short = 'c', value_name = "NAME")]
        channels: Vec<String>,
        /// From this simulated time (s).
        #[arg(long, value_name = "SECONDS")]
        from: Option<f64>,
        /// Up to this simulated time (s).
        #[arg(long, value_name = "SECONDS")]
        to: Option<f64>,
        /// Image width in pixels.
        #[arg(long, default_value_t = 1400)]
        width: u32,
    },
    /// Run AML tests: every TEST_ subroutine of every test file, each in a fresh
    /// interpreter, robot and world, once per variant, in parallel. Directives in comments
    /// (`--! world: FILE`, `--! seeds: 1..5`, ...) say what they run on; see the README.
    Test {
        /// Test files or directories to search for `*.aml` files with TEST_ subroutines
        /// (default: tests/ if there is one, else the current directory).
        paths: Vec<PathBuf>,
        /// Tests run at once (default: one per core).
        #[arg(short = 'j', long, value_name = "N")]
        jobs: Option<usize>,
        /// Write a JUnit XML report to FILE.
        #[arg(long, value_name = "FILE")]
        junit: Option<PathBuf>,
        /// Keep the MCAP trace of every failed test in DIR (passing tests leave none).
        #[arg(long, value_name = "DIR")]
        trace_failures: Option<PathBuf>,
        /// Run only the tests whose name or variant contains TEXT.
        #[arg(short = 'k', long, value_name = "TEXT")]
        filter: Option<String>,
        /// List the tests and their variants, and run nothing.
        #[arg(long)]
        list: bool,
        /// Stop a test after this many seconds of wall time (it is then an error).
        #[arg(long, value_name = "SECONDS", default_value_t = 300.0)]
        max_time: f64,
    },
    /// Run a program over worlds, seeds and jitter offsets, each run on a fresh cell, in
    /// parallel: a row per run (outcome, error, times, what it reported with RESULT) and the
    /// success rates, by world and by jitter distance. A failing run is a row, not a failure
    /// of the sweep (exit 0; 130 on Ctrl-C, with the rows done).
    Sweep(sweep::Options),
    /// Plan for a STRIPS task in PDDL: the plan in the IPC format (one action per line, then
    /// `; cost = N`) on standard output, the search's figures on standard error. Exit 0 with
    /// a plan, 1 when there is none, 2 for bad PDDL, 4 on the time limit.
    Plan {
        /// The domain file.
        domain: PathBuf,
        /// The problem file.
        problem: PathBuf,
        /// bfs, ucs, astar (optimal with an admissible heuristic), gbfs, or gps (means-ends
        /// analysis, incomplete).
        #[arg(long, default_value = "astar")]
        search: String,
        /// blind, hmax or lmcut (admissible), hadd or hff; by default lmcut for astar, hff for
        /// gbfs.
        #[arg(long)]
        heuristic: Option<String>,
        /// Give up after this many seconds of wall time (exit status 4).
        #[arg(long, value_name = "SECONDS")]
        time_limit: Option<f64>,
        /// Print the plan's triangle table too (as comment lines).
        #[arg(long)]
        triangle: bool,
    },
    /// Parse and check a program without running it: syntax, unknown names, arity. Several
    /// files are checked in order, each seeing the names the earlier ones define.
    Check {
        /// The program file(s).
        #[arg(required = true, num_args = 1..)]
        files: Vec<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let refused = match &cli.command {
        Some(Command::Replay { .. }) => cli.cell.refused_by("replay"),
        Some(Command::Plot { .. }) => cli.cell.refused_by("plot"),
        Some(Command::Plan { .. }) => cli.cell.refused_by("plan"),
        _ => None,
    };
    let viewed = cli.view.live.is_some() || cli.view.pace.is_some();
    let recording = cli.trace_encoding.is_some() || cli.tf_rate.is_some();
    let refused = refused.or_else(|| match &cli.command {
        Some(Command::Run { .. } | Command::Check { .. }) | None => None,
        Some(_) if cli.lang.is_some() => Some("--lang goes with aml run, aml check and the REPL".to_string()),
        Some(command) if recording && !matches!(command, Command::Test { .. }) => Some(
            "--trace-encoding and --tf-rate go with aml run, aml test and the REPL (a replay serves and reads the \
             trace's own)"
                .to_string(),
        ),
        Some(Command::Replay { .. }) if cli.view.pace.is_some() => {
            Some("aml replay --live takes no --pace: the app's playback controls set the speed".to_string())
        }
        Some(Command::Replay { json, at, line, trip, error, .. })
            if cli.view.live.is_some() && (*json || at.is_some() || line.is_some() || trip.is_some() || *error) =>
        {
            Some(
                "aml replay --live serves the whole trace: it takes no --json, --at, --line, --trip or --error"
                    .to_string(),
            )
        }
        Some(Command::Replay { .. }) => None,
        Some(_) if viewed => Some("--live and --pace go with aml run, aml replay (--live) and the REPL".to_string()),
        Some(_) => None,
    });
    if let Some(message) = refused {
        eprintln!("error: {message}");
        return ExitCode::from(host::Status::Syntax.code());
    }
    let pace = match cli.view.pace.as_deref().map(aml_sim::pace::Pace::parse).transpose() {
        Ok(pace) => pace,
        Err(message) => {
            eprintln!("error: --pace: {message}");
            return ExitCode::from(host::Status::Syntax.code());
        }
    };
    let mut format = aml_sim::trace::Format::default();
    if let Some(encoding) = cli.trace_encoding.as_deref().and_then(aml_sim::trace::Encoding::from_name) {
        format.encoding = encoding;
    }
    if let Some(hz) = cli.tf_rate {
        match format.with_tf_rate(hz) {
            Ok(with_rate) => format = with_rate,
            Err(message) => {
                eprintln!("error: --tf-rate: {message}");
                return ExitCode::from(host::Status::Syntax.code());
            }
        }
    }
    host::set_trace_format(format);
    let tracing = matches!(&cli.command, Some(Command::Run { trace: Some(_), .. }));
    if tracing || (cli.view.live.is_some() && !matches!(&cli.command, Some(Command::Replay { .. }))) {
        // The schemas' descriptors built while the robot, world and program are read.
        aml_sim::trace::prepare(format.encoding);
    }
    let view = host::View { live: cli.view.live, pace };
    let lang = cli.lang.as_deref().and_then(aml_core::eval::Lang::parse);
    let cell = host::Cell { robot: cli.cell.robot, world: cli.cell.world, seed: cli.cell.seed.unwrap_or(0) };
    let status = match cli.command {
        Some(Command::Run { files, max_time, trace }) => {
            run::run_files(&files, lang, max_time, trace.as_deref(), &cell, &view)
        }
        Some(Command::Test { paths, jobs, junit, trace_failures, filter, list, max_time }) => {
            let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            testing::run(&testing::Options { paths, jobs, junit, trace_failures, filter, list, max_time }, &cell)
        }
        Some(Command::Check { files }) => run::check_files(&files, lang, cell.robot.as_deref()),
        Some(Command::Sweep(options)) => sweep::run(&options, &cell),
        Some(Command::Plot { file, out, channels, from, to, width }) => {
            plot::run(&file, &out, &plot::PlotRequest { channels, from, to, width })
        }
        Some(Command::Replay { file, json, at, line, trip, error }) => match &view.live {
            Some(address) => replay::serve(&file, address),
            None => replay::run(&file, json, &replay::Jump { at, line, trip, error }),
        },
        Some(Command::Plan { domain, problem, search, heuristic, time_limit, triangle }) => plan::run(&plan::Request {
            domain: &domain,
            problem: &problem,
            search: &search,
            heuristic: heuristic.as_deref(),
            time_limit,
            triangle,
        }),
        None => repl::run(&cell, &view, lang.unwrap_or_default()),
    };
    ExitCode::from(status.code())
}
