//! Affixed frames (AFFIX, UNFIX, WHERE, MOVETO) on the simulated RS-1 in its workcell: the
//! world file's frames, frames that follow a part as the hand carries it and as it falls,
//! frames on the hand, and moves that bring an affixed frame to a goal.

use aml_core::eval::DiscardOutput;
use aml_core::value::Value;
use aml_sim::session::Role;
use aml_sim::{RobotModel, Session, SimOptions, SimRobot, World};

fn session() -> Session {
    let model = RobotModel::rs1().unwrap_or_else(|e| panic!("{e}"));
    let world = World::workcell().unwrap_or_else(|e| panic!("{e}"));
    let robot = SimRobot::new(&model, &world, &SimOptions::default()).unwrap_or_else(|e| panic!("{e}"));
    Session::new(robot, Box::new(DiscardOutput)).unwrap_or_else(|e| panic!("{e}"))
}

fn run(session: &mut Session, text: &str) -> Result<(), String> {
    let unit = session.compile("test", text, Role::Program).map_err(|e| format!("{e:?}"))?;
    session.run(&unit).map(|_| ()).map_err(|e| format!("[{}] {}", e.kind.code(), e.message))
}

/// The numbers of a global aggregate, flattened.
fn numbers(session: &Session, name: &str) -> Vec<f64> {
    fn flat(value: &Value, out: &mut Vec<f64>) {
        match value {
            Value::Agg(agg) => agg.items().iter().for_each(|v| flat(v, out)),
            other => out.extend(other.as_f64()),
        }
    }
    let mut out = Vec::new();
    flat(&session.interp().global(name).unwrap_or_else(|| panic!("no {name}")), &mut out);
    out
}

fn close(a: &[f64], b: &[f64], tolerance: f64) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance)
}

/// Takes the bolt from the feeder (the fingertips 1.55 in above its tip) and lifts it out.
const PICK: &str = "
    MOVE(GRIPPER, 1.2);
    MOVEF(<<25, 20, 6.55>, EULERROT(<180, 0, 0>)>);
    MOVEF(<<25, 20, 1.55>, EULERROT(<180, 0, 0>)>);
    GRASP(0, 16);
    DMOVE(JZ, 5);
";

#[test]
fn the_world_files_frames_are_where_their_objects_put_them() {
    let mut session = session();
    run(&mut session, "BORE = WHERE('beam_bore'); TIP = WHERE('BOLT_TIP'); GRIP = WHERE('bolt_grasp');")
        .unwrap_or_else(|e| panic!("{e}"));
    // The beam at <20, 15, 0> turned 90 degrees: <0, 2, 3> in its frame is <18, 15, 3>.
    assert!(close(&numbers(&session, "BORE")[..3], &[18.0, 15.0, 3.0], 1e-6), "{:?}", numbers(&session, "BORE"));
    assert!(close(&numbers(&session, "TIP")[..3], &[25.0, 20.0, 0.0], 1e-3));
    // The grasp frame points down, 1.55 in up the bolt.
    let grip = numbers(&session, "GRIP");
    assert!(close(&grip[..3], &[25.0, 20.0, 1.55], 1e-3), "{grip:?}");
    assert!((grip[11] + 1.0).abs() < 1e-3, "its Z points down: {grip:?}");
}

#[test]
fn a_frame_on_a_part_follows_it_in_the_hand_and_when_it_falls() {
    let mut session = session();
    run(&mut session, PICK).unwrap_or_else(|e| panic!("{e}"));
    run(&mut session, "DMOVE(<JX, JY>, <-5, -3>); HELD = WHERE('bolt_tip'); TOOL = QFRAME();")
        .unwrap_or_else(|e| panic!("{e}"));
    let (held, tool) = (numbers(&session, "HELD"), numbers(&session, "TOOL"));
    // Carried: the tip 1.55 in below the fingertips, wherever the hand took it.
    assert!(close(&held[..3], &[tool[0], tool[1], tool[2] - 1.55], 0.01), "{held:?} with the tool at {tool:?}");
    // Let go 5 in up: the bolt falls to the table, and its tip frame with it.
    run(&mut session, "MOVE(GRIPPER, 2); DELAY(1); FALLEN = WHERE('bolt_tip'); SEEN = LOCATE('bolt');")
        .unwrap_or_else(|e| panic!("{e}"));
    let (fallen, seen) = (numbers(&session, "FALLEN"), numbers(&session, "SEEN"));
    assert!(fallen[2] < 1.0, "the tip fell to {fallen:?}");
    assert!(close(&fallen, &seen, 1e-9), "the frame is the bolt's: {fallen:?} against {seen:?}");
}

#[test]
fn frames_affixed_to_the_hand_and_the_tool_move_with_them_until_unfixed() {
    let mut session = session();
    let offset = "<<0, 0, 2>, EULERROT(<0, 0, 0>)>";
    run(&mut session, &format!("AFFIX('probe', 'TOOL', {offset}); AFFIX('palm', 'hand', {offset});"))
        .unwrap_or_else(|e| panic!("{e}"));
    run(&mut session, "DMOVE(<JX, JYAW>, <3, 30>); P = WHERE('probe'); T = QFRAME();")
        .unwrap_or_else(|e| panic!("{e}"));
    let (p, t) = (numbers(&session, "P"), numbers(&session, "T"));
    // 2 in out along the tool's Z (down), turned with it.
    assert!(close(&p[..3], &[t[0] + 2.0 * t[5], t[1] + 2.0 * t[8], t[2] + 2.0 * t[11]], 1e-9), "{p:?} {t:?}");
    assert!(close(&p[3..], &t[3..], 1e-9));
    run(&mut session, "UNFIX('probe');").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        run(&mut session, "WHERE('probe');"),
        Err("[ROBOT] there is no affixed frame 'probe'; affixed are bolt_tip, bolt_grasp, beam_bore, palm".to_string())
    );
    // Affixing again replaces the frame.
    run(&mut session, "AFFIX('palm', 'TOOL', <<0, 0, 0>, EULERROT(<0, 0, 0>)>); A = WHERE('palm'); T = QFRAME();")
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(close(&numbers(&session, "A"), &numbers(&session, "T"), 1e-9));
}

#[test]
fn moveto_brings_the_carried_part_s_frame_to_the_goal() {
    let mut session = session();
    run(&mut session, PICK).unwrap_or_else(|e| panic!("{e}"));
    // AL's MOVE bolt_tip TO beam_bore, 2 in above it: the arm goes where the tip lands there.
    let above = "DOT(WHERE('beam_bore'), <<0, 0, 2>, EULERROT(<0, 0, 0>)>)";
    run(&mut session, &format!("MOVETO('bolt_tip', {above}); TIP = WHERE('bolt_tip');"))
        .unwrap_or_else(|e| panic!("{e}"));
    let tip = numbers(&session, "TIP");
    assert!(close(&tip[..3], &[18.0, 15.0, 5.0], 0.01), "{tip:?}");
    // A goal given by name: the frame itself (the tip at the bore's mouth).
    run(&mut session, "MOVETO('bolt_tip', 'beam_bore', <1, 10, 10>); TIP = WHERE('bolt_tip');")
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(close(&numbers(&session, "TIP")[..3], &[18.0, 15.0, 3.0], 0.01), "{:?}", numbers(&session, "TIP"));
}

#[test]
fn what_cannot_be_affixed_or_moved_is_an_error() {
    let mut session = session();
    let origin = "<<0, 0, 0>, EULERROT(<0, 0, 0>)>";
    assert_eq!(
        run(&mut session, &format!("AFFIX('x', 'crane', {origin});")),
        Err("[ROBOT] AFFIX attaches to 'HAND', 'TOOL' or an object of the world (table, feeder, bolt, beam, pallet, tray, part1, part2, part3, part4, part5, part6, part7, part8, part9, peg1, peg2, peg3, disk1, disk2, disk3); there is no 'crane'".to_string())
    );
    assert_eq!(
        run(&mut session, &format!("AFFIX('beam', 'TOOL', {origin});")),
        Err("[ROBOT] a frame cannot be named 'beam': beam is an object or link".to_string())
    );
    assert_eq!(
        run(&mut session, "MOVETO('beam_bore', 'bolt_tip');"),
        Err("[VALUE] 'beam_bore' is affixed to beam, which the hand does not hold: moving the arm does not move it"
            .to_string())
    );
    assert_eq!(
        run(&mut session, "UNFIX('nothing');")
            .map_err(|e| e.starts_with("[ROBOT] there is no affixed frame 'nothing'")),
        Err(true)
    );
}

#[test]
fn a_reset_keeps_the_world_files_frames_only() {
    let mut session = session();
    run(&mut session, "AFFIX('probe', 'TOOL', <<0, 0, 1>, EULERROT(<0, 0, 0>)>);").unwrap_or_else(|e| panic!("{e}"));
    session.robot().lock().reset().unwrap_or_else(|e| panic!("{e}"));
    assert!(run(&mut session, "WHERE('probe');").is_err());
    assert!(run(&mut session, "WHERE('beam_bore');").is_ok());
}
