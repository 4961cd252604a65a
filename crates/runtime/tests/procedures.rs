//! The shipped procedures pass the checker, and procedures written wrong fail it on the
//! property they break, with a counterexample trace.

use odocab_runtime::event::Event;
use odocab_runtime::procedure::{
    shipped, Actuation, Automaton, Description, Handling, Outcome, Position, TaskKind,
};
use odocab_runtime::verify::{check, dot, Verdict};
use odocab_runtime::Events;

fn compiled(d: &Description) -> Automaton {
    Automaton::compile(d, &shipped::description).expect("compiles")
}

fn failing(v: &Verdict) -> Vec<&'static str> {
    v.checks
        .iter()
        .filter(|c| !c.holds)
        .map(|c| c.property)
        .collect()
}

fn manual_with(event: Event, handling: Handling) -> Description {
    Description::new("broken", "manual with one rule changed")
        .await_event("wait", Event::DriverLive)
        .tasks("drive", &[TaskKind::Drive])
        .rule(event, handling)
        .rule(Event::DriverLost, Handling::Goto("wait".into()))
}

#[test]
fn every_shipped_procedure_holds_all_four_properties() {
    for name in shipped::names() {
        let a = shipped::automaton(name).expect(name);
        let v = check(&a);
        assert!(v.holds(), "{name}: {:#?}", v.checks);
        assert!(v.states >= 4 && v.transitions > v.states, "{name}: {v:?}");
    }
}

#[test]
fn manual_reaches_its_steps_and_every_kind_of_end() {
    let v = check(&shipped::automaton("manual").expect("manual"));
    for p in [
        "wait",
        "drive",
        "controlled stop",
        "end: stopped",
        "end: failed",
        "end: e-stopped",
    ] {
        assert!(
            v.positions.iter().any(|x| x == p),
            "{p} not reached: {:?}",
            v.positions
        );
    }
    // Manual driving never ends by itself.
    assert!(!v.positions.iter().any(|x| x == "end: done"));
}

#[test]
fn awaiting_an_event_nothing_raises_is_a_deadlock() {
    let d = Description::new("waits", "awaits a task's end with no task running")
        .await_event("wait", Event::TaskDone)
        .tasks("stop", &[TaskKind::Stop]);
    let v = check(&compiled(&d));
    assert_eq!(failing(&v), ["no_deadlock"]);
    let c = &v.checks[0];
    assert!(
        c.counterexample.last().expect("trace").contains("wait"),
        "{c:?}"
    );
}

#[test]
fn driving_on_after_the_driver_is_lost_breaks_live_source() {
    let d = Description::new("unsafe", "reports the driver's loss and drives on")
        .await_event("wait", Event::DriverLive)
        .tasks("drive", &[TaskKind::Drive])
        .rule(Event::DriverLost, Handling::Report);
    let v = check(&compiled(&d));
    assert_eq!(failing(&v), ["live_source"]);
    let trace = &v.checks[3].counterexample;
    assert!(trace.iter().any(|l| l.contains("driver_lost")), "{trace:?}");
}

#[test]
fn a_fatal_exception_merely_reported_breaks_fatal_brakes() {
    let v = check(&compiled(&manual_with(
        Event::SensorFault,
        Handling::Report,
    )));
    assert_eq!(failing(&v), ["fatal_brakes"]);
}

#[test]
fn a_stop_request_ignored_everywhere_breaks_always_ends() {
    // Manual driving with its limits restarting the task (as shipped) and stop
    // requests ignored: nothing but an emergency can end it.
    let d = manual_with(Event::StopRequest, Handling::Report)
        .rule(Event::SteerOverLimit, Handling::Restart)
        .rule(Event::SpeedOverLimit, Handling::Restart);
    let v = check(&compiled(&d));
    assert!(failing(&v).contains(&"always_ends"), "{:?}", v.checks);
}

#[test]
fn steering_over_the_limit_is_reported_and_driving_goes_on() {
    let a = shipped::automaton("manual").expect("manual");
    let live = Events::of(&[Event::DriverLive, Event::AtRest]);
    let s = a.react(a.start(), live).state;
    assert_eq!(a.actuation(s), Actuation::DriveByDriver);
    let r = a.react(
        s,
        Events::of(&[Event::DriverLive, Event::Moving, Event::SteerOverLimit]),
    );
    assert!(r.reported.contains(Event::SteerOverLimit));
    assert!(r.started, "the task restarts");
    assert_eq!(a.actuation(r.state), Actuation::DriveByDriver);
    // Loss of the driver brakes.
    let lost = a.react(r.state, Events::of(&[Event::DriverLost, Event::Moving]));
    assert_eq!(a.actuation(lost.state), Actuation::Brake);
    assert_eq!(lost.cause, Some(Event::DriverLost));
}

#[test]
fn a_scenario_plays_its_script_then_stops_controlled() {
    let a = shipped::automaton("circles50").expect("circles50");
    let s = a.react(a.start(), Events::of(&[Event::AtRest])).state;
    assert_eq!(a.actuation(s), Actuation::DriveByScript);
    let s = a
        .react(s, Events::of(&[Event::Moving, Event::TaskDone]))
        .state;
    assert_eq!(a.actuation(s), Actuation::Decelerate);
    let s = a.react(s, Events::of(&[Event::AtRest])).state;
    assert_eq!(s.position, Position::Ended(Outcome::Done));
    // A script does not start on a moving vehicle: its precondition fails, a stop.
    let r = a.react(a.start(), Events::of(&[Event::Moving]));
    assert!(r.reported.contains(Event::PreconditionFailed));
    assert_eq!(r.state.position, Position::Stopping);
}

#[test]
fn the_same_event_trace_gives_the_same_reactions() {
    let a = shipped::automaton("manual").expect("manual");
    let inputs = a.inputs(a.start());
    let trace: Vec<Events> = inputs.subsets().step_by(37).collect();
    let run = || {
        let mut s = a.start();
        trace
            .iter()
            .map(|&e| {
                let r = a.react(s, e);
                s = r.state;
                r
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn compile_errors_name_the_problem() {
    let two_drivers = Description::new("x", "").tasks("a", &[TaskKind::Drive, TaskKind::Stop]);
    let e = Automaton::compile(&two_drivers, &shipped::description).expect_err("two actuators");
    assert!(e.to_string().contains("at most one that drives"), "{e}");
    let bad_goto = manual_with(Event::SteerOverLimit, Handling::Goto("nowhere".into()));
    let e = Automaton::compile(&bad_goto, &shipped::description).expect_err("label");
    assert!(e.to_string().contains("nowhere"), "{e}");
    let looped = Description::new("loop", "").procedure("again", "loop");
    let lib = |n: &str| (n == "loop").then(|| looped.clone());
    let e = Automaton::compile(&looped, &lib).expect_err("cycle");
    assert!(e.to_string().contains("includes itself"), "{e}");
}

#[test]
fn procedure_files_report_key_and_line() {
    let text = "name = \"x\"\n[[step]]\ntasks = [\"fly\"]\n";
    let e = Description::from_toml(text).expect_err("unknown task");
    assert!(
        e.to_string().contains("step[0].tasks") && e.to_string().contains("fly"),
        "{e}"
    );
    let text = "name = \"x\"\ncolour = 1\n";
    let e = Description::from_toml(text).expect_err("unknown key");
    assert!(
        e.to_string().contains("colour") && e.to_string().contains("line 2"),
        "{e}"
    );
}

#[test]
fn names_and_labels_are_one_line() {
    // The fuzzer's input (fuzz/corpus/procedure_toml/crash-multiline-name.toml): a name
    // of several lines, echoed by "NAME: no steps", made an error of several lines.
    let multiline = "name = '''x\n\n[[step]]'''\n";
    let empty = "name = \" \"\n[[step]]\ntasks = [\"stop\"]\n";
    let label = "name = \"x\"\n[[step]]\nlabel = \"a\\tb\"\ntasks = [\"stop\"]\n";
    let goto = "name = \"x\"\n[[step]]\ntasks = [\"stop\"]\n\
                [[rule]]\non = \"estop\"\ndo = \"goto\"\nstep = \"a\\rb\"\n";
    let include = "name = \"x\"\n[[step]]\nprocedure = \"\"\n";
    for (text, key) in [
        (multiline, "name:"),
        (empty, "name: is empty"),
        (label, "step[0].label:"),
        (goto, "rule[0].step:"),
        (include, "step[0].procedure: is empty"),
    ] {
        let e = Description::from_toml(text).expect_err(text).to_string();
        assert!(e.contains(key) && !e.contains('\n'), "{text:?}: {e}");
    }
}

#[test]
fn the_drawing_has_every_position_and_labelled_edges() {
    let a = shipped::automaton("manual").expect("manual");
    let text = dot(&a, "manual");
    assert!(text.starts_with("digraph \"manual\""));
    for p in [
        "wait",
        "drive",
        "end: failed",
        "driver_live",
        "driver_lost",
        "sensor_fault",
    ] {
        assert!(text.contains(p), "{p} missing:\n{text}");
    }
}

#[test]
fn the_shipped_hour_file_includes_mixed_twenty_times_and_holds() {
    let text = include_str!("../../../config/procedures/hour.toml");
    let d = Description::from_toml(text).expect("hour.toml");
    let a = compiled(&d);
    let scripts = a
        .steps
        .iter()
        .filter(|s| s.tasks.contains(&TaskKind::Script("mixed".into())))
        .count();
    assert_eq!(scripts, 20);
    assert!(check(&a).holds());
}
