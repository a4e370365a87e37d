//! The simulator's outward interface, seen by a small recording observer of the test's own:
//! every tick and every event arrives, in order, with the state of that moment, and two
//! observers see the same run.

use aml_core::eval::DiscardOutput;
use aml_sim::observe::{HostEvent, SimEvent, SimObserver, SimState};
use aml_sim::session::Role;
use aml_sim::{RobotModel, Session, SimOptions, SimRobot, World};
use std::sync::{Arc, Mutex};

/// What the observer saw: one line per event, and the ticks.
#[derive(Default)]
struct Seen {
    lines: Vec<String>,
    ticks: Vec<u64>,
}

struct Recording(Arc<Mutex<Seen>>);

impl SimObserver for Recording {
    fn tick(&mut self, state: &SimState<'_>) {
        self.0.lock().unwrap_or_else(|p| p.into_inner()).ticks.push(state.ticks);
    }

    fn event(&mut self, state: &SimState<'_>, event: &SimEvent<'_>) {
        let line = match event {
            SimEvent::MoveStarted(request) => format!("move started {:?} at tick {}", request.joints, state.ticks),
            SimEvent::MoveEnded { end, message, .. } => format!("move ended {} {}", end.name(), message.is_some()),
            SimEvent::MoveRefused { joints, .. } => format!("move refused {joints:?}"),
            SimEvent::MonitorTripped { trip, .. } => format!("monitor {} tripped", trip.monitor),
            SimEvent::ProtectiveStop { bodies, .. } => format!("protective stop {} {}", bodies[0], bodies[1]),
            SimEvent::Restarted => format!("restarted at tick {}", state.ticks),
            SimEvent::FrameAffixed { name, .. } => format!("affixed {name}"),
            SimEvent::FrameUnfixed { name } => format!("unfixed {name}"),
            SimEvent::Fault { message } => message.to_string(),
            SimEvent::Host(HostEvent::Program(program)) if program.depth == 0 => {
                format!("{} {}", program.kind.name(), program.text)
            }
            SimEvent::Host(HostEvent::Program(_)) => return,
            SimEvent::Host(HostEvent::Output(text)) => format!("output {text:?}"),
            SimEvent::Host(HostEvent::Error(message)) => {
                format!("error {}", message.lines().next().unwrap_or(""))
            }
            SimEvent::Host(HostEvent::Uncaught { rendered, error, .. }) => {
                assert!(rendered.contains(&error.message), "{rendered} against {}", error.message);
                format!("error {}", rendered.lines().next().unwrap_or(""))
            }
            SimEvent::Host(HostEvent::Source { name, .. }) => format!("source {name}"),
        };
        self.0.lock().unwrap_or_else(|p| p.into_inner()).lines.push(line);
    }
}

fn session() -> Session {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    Session::new(robot, Box::new(DiscardOutput)).unwrap_or_else(|e| panic!("{e}"))
}

fn run(session: &mut Session, name: &str, text: &str) -> Result<(), String> {
    let unit = session.compile(name, text, Role::Program).map_err(|e| format!("{e:?}"))?;
    session.run(&unit).map(|_| ()).map_err(|e| e.kind.code().to_string())
}

#[test]
fn an_observer_is_told_every_tick_and_event_in_order() {
    let mut session = session();
    let (first, second) = (Arc::new(Mutex::new(Seen::default())), Arc::new(Mutex::new(Seen::default())));
    session.host().observe(Box::new(Recording(first.clone())));
    session.host().observe(Box::new(Recording(second.clone())));

    assert_eq!(run(&mut session, "a", "MOVE(<JX, JY>, <5, 5>); DISPLAY('over the pallet');"), Ok(()));
    let guarded = "M = MONITOR(<FZ>, OUTSIDE, -1000, 5); MOVE(JZ, 0, <0.5, 40, 40>, M);";
    assert_eq!(run(&mut session, "b", guarded), Ok(()));
    assert_eq!(run(&mut session, "c", "MOVE(JZ, 0);"), Err("COLLISION".to_string()));
    assert_eq!(run(&mut session, "d", "MOVE(JZ, 1000);"), Err("LIMIT".to_string()));
    assert!(run(&mut session, "e", "X = ;").is_err());
    let ticks_before_reset = session.robot().lock().ticks();
    session.robot().lock().reset().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run(&mut session, "f", "DELAY(0.005);"), Ok(()));

    let seen = first.lock().unwrap_or_else(|p| p.into_inner());
    let expected = [
        "source a",
        "statement_start MOVE(<JX, JY>, <5, 5>);",
        "move started [0, 1] at tick 0",
        "move ended done false",
        "statement_end MOVE(<JX, JY>, <5, 5>);",
        "statement_start DISPLAY('over the pallet');",
        "output \"over the pallet\\n\"",
        "statement_end DISPLAY('over the pallet');",
        "source b",
        "statement_start M = MONITOR(<FZ>, OUTSIDE, -1000, 5);",
        "statement_end M = MONITOR(<FZ>, OUTSIDE, -1000, 5);",
        "statement_start MOVE(JZ, 0, <0.5, 40, 40>, M);",
    ];
    assert_eq!(seen.lines[..expected.len()], expected, "all: {:#?}", seen.lines);
    let rest: Vec<&str> = seen.lines[expected.len()..].iter().map(String::as_str).collect();
    let position =
        |line: &str| rest.iter().position(|l| l.starts_with(line)).unwrap_or_else(|| panic!("no {line}: {rest:#?}"));
    assert!(rest[0].starts_with("move started [2]"), "{rest:#?}");
    assert!(position("monitor 0 tripped") < position("move ended monitor false"));
    assert!(position("protective stop left_finger pallet") < position("move ended collision true"));
    assert!(
        position("move ended collision true")
            < position("error [COLLISION] Error: protective stop: the arm touched left_finger and pallet")
    );
    assert!(position("move refused [2]") < position("source e"));
    assert!(rest.iter().any(|l| l.starts_with("error syntax errors in e: nothing of it ran")), "{rest:#?}");
    assert_eq!(position("restarted at tick 0") + 1, position("source f"));

    // Every tick once, numbered from 1 after the start and again after the reset.
    let restart = seen
        .ticks
        .iter()
        .position(|&t| t == 1)
        .and_then(|first_one| seen.ticks[first_one + 1..].iter().position(|&t| t == 1).map(|i| i + first_one + 1));
    let restart = restart.unwrap_or_else(|| panic!("no second start"));
    assert!(seen.ticks[..restart].iter().copied().eq(1..=ticks_before_reset));
    assert_eq!(seen.ticks[restart..], [1, 2, 3, 4, 5]);

    // A second observer sees the same run.
    let other = second.lock().unwrap_or_else(|p| p.into_inner());
    assert_eq!(other.lines, seen.lines);
    assert_eq!(other.ticks, seen.ticks);
}

#[test]
fn observers_change_nothing_the_simulation_does() {
    let program = "MOVE(<JX, JY>, <5, 5>); M = MONITOR(<FZ>, OUTSIDE, -1000, 5); MOVE(JZ, 0, <0.5, 40, 40>, M);";
    let end_state = |observed: bool| {
        let mut session = session();
        if observed {
            session.host().observe(Box::new(Recording(Arc::new(Mutex::new(Seen::default())))));
        }
        assert_eq!(run(&mut session, "p", program), Ok(()));
        let sim = session.robot().lock();
        (sim.ticks(), sim.positions().to_vec(), sim.readings().to_vec())
    };
    let (plain, observed) = (end_state(false), end_state(true));
    assert_eq!(plain.0, observed.0);
    assert_eq!(
        plain.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        observed.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(
        plain.2.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        observed.2.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
    );
}

#[test]
fn faults_are_told_once_when_they_happen_and_again_after_a_reset() {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots");
    let text = "base = \"blocks.toml\"\n\
                [[faults]]\nkind = \"push\"\nobject = \"b\"\nat_s = 0.01\nby_in = [0, 2, 0]\n\
                [[faults]]\nkind = \"drop\"\nat_s = 0.02\n";
    let world = World::load(text, &dir).unwrap_or_else(|e| panic!("{e}"));
    let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut session = Session::new(robot, Box::new(DiscardOutput)).unwrap_or_else(|e| panic!("{e}"));
    let seen = Arc::new(Mutex::new(Seen::default()));
    session.host().observe(Box::new(Recording(seen.clone())));
    assert_eq!(run(&mut session, "a", "DELAY(0.05);"), Ok(()));
    session.robot().lock().reset().unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(run(&mut session, "b", "DELAY(0.05);"), Ok(()));
    let seen = seen.lock().unwrap_or_else(|p| p.into_inner());
    let faults: Vec<&str> = seen.lines.iter().filter(|l| l.starts_with("fault")).map(String::as_str).collect();
    let once = ["fault: 'b' was pushed by <0.0, 2.0, 0.0> in", "fault: a drop was due, but the hand held nothing"];
    assert_eq!(faults, [once, once].concat(), "all: {:#?}", seen.lines);
}
