//! Exhaustive exploration of a procedure's automaton (what ORCCAD obtained with formal
//! methods): every state reachable from every start, under every set of events that
//! can occur in one tick, and four properties checked on the whole graph.
//!
//! - **No deadlock**: from every reachable state that has not ended, ordinary events
//!   (no e-stop, no fatal exception, no stop request) can still move the procedure to
//!   another position: no step waits for an event that cannot come.
//! - **Always ends**: from every reachable state an end is reachable without an e-stop
//!   or a fatal exception (a stop request included): the procedure can be stopped.
//! - **Fatal brakes**: every tick with a type-3 exception or an e-stop ends the
//!   procedure braked, and every end is braked and stays so.
//! - **Live source**: no reachable state drives by the driver's commands while no live
//!   driver sends them.
//!
//! The checker works on any [`Checkable`] automaton, so its tests can hand it broken
//! ones and see each property fail.

use crate::event::{Event, Events};
use crate::exception::Level;
use crate::procedure::{Actuation, Automaton, Position, State};
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt::Debug;
use std::hash::Hash;

/// What the checker needs of an automaton.
pub trait Checkable {
    /// A state.
    type State: Copy + Ord + Hash + Debug;
    /// The states before the first tick.
    fn initial(&self) -> Vec<Self::State>;
    /// The events that can occur in a state.
    fn inputs(&self, state: Self::State) -> Events;
    /// The next state under one tick's events.
    fn next(&self, state: Self::State, events: Events) -> Self::State;
    /// What the actuators do there.
    fn actuation(&self, state: Self::State) -> Actuation;
    /// Whether the procedure has ended there.
    fn ended(&self, state: Self::State) -> bool;
    /// Whether a live driver sends commands there.
    fn driver_live(&self, state: Self::State) -> bool;
    /// The position, for "moved" and for drawing (states differing only in context
    /// share it).
    fn position(&self, state: Self::State) -> String;
    /// The event that makes `events` move `state`, for the drawing's labels.
    fn cause(&self, state: Self::State, events: Events) -> Option<Event> {
        let _ = state;
        events.iter().next()
    }
}

impl Checkable for Automaton {
    type State = State;
    fn initial(&self) -> Vec<State> {
        self.initial_states().to_vec()
    }
    fn inputs(&self, state: State) -> Events {
        Automaton::inputs(self, state)
    }
    fn next(&self, state: State, events: Events) -> State {
        self.react(state, events).state
    }
    fn actuation(&self, state: State) -> Actuation {
        Automaton::actuation(self, state)
    }
    fn cause(&self, state: State, events: Events) -> Option<Event> {
        self.react(state, events).cause
    }
    fn ended(&self, state: State) -> bool {
        matches!(state.position, Position::Ended(_))
    }
    fn driver_live(&self, state: State) -> bool {
        state.context.driver_live
    }
    fn position(&self, state: State) -> String {
        match state.position {
            Position::Start => "start".into(),
            Position::Step(i) => self
                .steps
                .get(usize::from(i))
                .map_or_else(|| format!("step {i}"), |s| s.label.clone()),
            Position::Stopping => "controlled stop".into(),
            Position::Ended(o) => format!("end: {}", outcome_name(o)),
        }
    }
}

fn outcome_name(o: crate::procedure::Outcome) -> &'static str {
    use crate::procedure::Outcome;
    match o {
        Outcome::Done => "done",
        Outcome::Stopped => "stopped",
        Outcome::Failed => "failed",
        Outcome::Estopped => "e-stopped",
    }
}

/// Whether an event is an emergency (e-stop or type 3).
fn emergency(e: Event) -> bool {
    e == Event::Estop || e.level() == Some(Level::Fatal)
}

/// One property's verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// Its name (`no_deadlock`, `always_ends`, `fatal_brakes`, `live_source`).
    pub property: &'static str,
    /// Whether it holds.
    pub holds: bool,
    /// When it does not: a shortest trace from a start, one tick's events per line,
    /// ending where the property fails.
    pub counterexample: Vec<String>,
}

/// The checker's result for one automaton.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// States reached.
    pub states: usize,
    /// Transitions explored (state × event set).
    pub transitions: usize,
    /// Positions reached, in discovery order.
    pub positions: Vec<String>,
    /// The four properties.
    pub checks: Vec<Check>,
}

impl Verdict {
    /// Whether every property holds.
    pub fn holds(&self) -> bool {
        self.checks.iter().all(|c| c.holds)
    }
}

/// The reachable graph: states, their successors with the event sets leading there,
/// and a parent of each state on a shortest path from a start.
struct Graph<S> {
    edges: BTreeMap<S, Vec<(Events, S)>>,
    parent: BTreeMap<S, Option<(S, Events)>>,
    order: Vec<S>,
}

fn explore<A: Checkable>(a: &A) -> Graph<A::State> {
    let mut g = Graph {
        edges: BTreeMap::new(),
        parent: BTreeMap::new(),
        order: Vec::new(),
    };
    let mut queue = VecDeque::new();
    for s in a.initial() {
        if g.parent.insert(s, None).is_none() {
            queue.push_back(s);
            g.order.push(s);
        }
    }
    while let Some(s) = queue.pop_front() {
        let mut out = Vec::new();
        for events in a.inputs(s).subsets() {
            let t = a.next(s, events);
            out.push((events, t));
            if let std::collections::btree_map::Entry::Vacant(v) = g.parent.entry(t) {
                v.insert(Some((s, events)));
                g.order.push(t);
                queue.push_back(t);
            }
        }
        g.edges.insert(s, out);
    }
    g
}

impl<S: Copy + Ord> Graph<S> {
    /// Which states (by their index in `order`) hold, over the edges whose event set
    /// passes `allowed`: `from` holds if `target(from, to)` for one of its edges, or if
    /// `through(from, to)` and `to` holds. One backward pass over the graph
    /// (each edge once), where asking every state for its reachable set was quadratic in
    /// the states: `config/procedures/hour.toml` (twenty steps) took over 10 s to verify
    /// in the fuzz build, a libFuzzer timeout.
    fn reaching(
        &self,
        allowed: impl Fn(Events) -> bool,
        target: impl Fn(usize, usize) -> bool,
        through: impl Fn(usize, usize) -> bool,
    ) -> Vec<bool> {
        let index: BTreeMap<S, usize> = self
            .order
            .iter()
            .enumerate()
            .map(|(i, &s)| (s, i))
            .collect();
        let mut good = vec![false; self.order.len()];
        let mut back: Vec<Vec<usize>> = vec![Vec::new(); self.order.len()];
        let mut queue = VecDeque::new();
        for (i, s) in self.order.iter().enumerate() {
            for &(e, t) in self.edges.get(s).into_iter().flatten() {
                let Some(&j) = index.get(&t) else { continue };
                if !allowed(e) {
                    continue;
                }
                if target(i, j) {
                    if !good[i] {
                        good[i] = true;
                        queue.push_back(i);
                    }
                } else if through(i, j) {
                    back[j].push(i);
                }
            }
        }
        while let Some(j) = queue.pop_front() {
            for &i in &back[j] {
                if !good[i] {
                    good[i] = true;
                    queue.push_back(i);
                }
            }
        }
        good
    }

    fn trace(&self, to: S, describe: impl Fn(S) -> String) -> Vec<String> {
        let mut lines = vec![format!("at {}", describe(to))];
        let mut s = to;
        while let Some(Some((p, e))) = self.parent.get(&s) {
            lines.push(format!("{} --[{e}]-->", describe(*p)));
            s = *p;
        }
        lines.reverse();
        lines
    }
}

/// Explores `automaton` and checks the four properties.
pub fn check<A: Checkable>(a: &A) -> Verdict {
    let g = explore(a);
    let describe = |s: A::State| format!("{} {:?}", a.position(s), s);
    let ordinary = |e: Events| !e.iter().any(emergency) && !e.contains(Event::StopRequest);
    let calm = |e: Events| !e.iter().any(emergency);
    let mut checks = Vec::new();
    let first_failing =
        |pred: &dyn Fn(A::State) -> bool| g.order.iter().copied().find(|&s| !pred(s));

    // A state has no deadlock if ordinary events take it to another position: through
    // states of its own position, to one with an ordinary edge out of that position.
    let position: Vec<String> = g.order.iter().map(|&s| a.position(s)).collect();
    let moves = g.reaching(
        ordinary,
        |i, j| position[i] != position[j],
        |i, j| position[i] == position[j],
    );
    let deadlock = g
        .order
        .iter()
        .enumerate()
        .find(|&(i, &s)| !a.ended(s) && !moves[i])
        .map(|(_, &s)| s);
    checks.push(verdict(
        "no_deadlock",
        deadlock.map(|s| g.trace(s, describe)),
    ));

    // A state always ends if it has ended or calm events lead it to an end.
    let ended: Vec<bool> = g.order.iter().map(|&s| a.ended(s)).collect();
    let ends = g.reaching(calm, |_, j| ended[j], |_, _| true);
    let stuck = g
        .order
        .iter()
        .enumerate()
        .find(|&(i, _)| !ended[i] && !ends[i])
        .map(|(_, &s)| s);
    checks.push(verdict("always_ends", stuck.map(|s| g.trace(s, describe))));

    let mut fatal = None;
    'states: for &s in &g.order {
        if a.ended(s) && a.actuation(s) != Actuation::Brake {
            fatal = Some(g.trace(s, describe));
            break;
        }
        for &(e, t) in g.edges.get(&s).into_iter().flatten() {
            let braked = a.ended(t) && a.actuation(t) == Actuation::Brake;
            let ended_left = a.ended(s) && a.position(t) != a.position(s);
            if (e.iter().any(emergency) && !braked) || ended_left {
                let mut trace = g.trace(s, describe);
                trace.push(format!("--[{e}]--> {}", describe(t)));
                fatal = Some(trace);
                break 'states;
            }
        }
    }
    checks.push(verdict("fatal_brakes", fatal));

    let unsourced =
        first_failing(&|s| a.actuation(s) != Actuation::DriveByDriver || a.driver_live(s));
    checks.push(verdict(
        "live_source",
        unsourced.map(|s| g.trace(s, describe)),
    ));

    let mut positions = Vec::new();
    for &s in &g.order {
        let p = a.position(s);
        if !positions.contains(&p) {
            positions.push(p);
        }
    }
    Verdict {
        states: g.order.len(),
        transitions: g.edges.values().map(Vec::len).sum(),
        positions,
        checks,
    }
}

fn verdict(property: &'static str, counterexample: Option<Vec<String>>) -> Check {
    Check {
        property,
        holds: counterexample.is_none(),
        counterexample: counterexample.unwrap_or_default(),
    }
}

/// The automaton drawn at the level of positions (Graphviz DOT): one node per position
/// reached, one edge per pair of positions, labelled with the events that cause it.
pub fn dot<A: Checkable>(a: &A, name: &str) -> String {
    let g = explore(a);
    let mut nodes: Vec<String> = Vec::new();
    let mut edges: BTreeMap<(usize, usize), BTreeSet<String>> = BTreeMap::new();
    let id = |p: String, nodes: &mut Vec<String>| match nodes.iter().position(|n| *n == p) {
        Some(i) => i,
        None => {
            nodes.push(p);
            nodes.len() - 1
        }
    };
    let mut style: BTreeMap<usize, Actuation> = BTreeMap::new();
    for &s in &g.order {
        let from = id(a.position(s), &mut nodes);
        style.insert(from, a.actuation(s));
        for &(e, t) in g.edges.get(&s).into_iter().flatten() {
            let to = id(a.position(t), &mut nodes);
            let cause = a.cause(s, e);
            // A loop is drawn only when an event is handled in place (a restart).
            if to != from || cause.is_some() {
                let first = a.position(s) == "start";
                let label = cause.map_or(if first { "start" } else { "tick" }, Event::name);
                edges
                    .entry((from, to))
                    .or_default()
                    .insert(label.to_string());
            }
        }
    }
    let mut out =
        format!("digraph \"{name}\" {{\n  rankdir=LR;\n  node [fontname=\"sans-serif\"];\n");
    for (i, n) in nodes.iter().enumerate() {
        let (shape, color) = match (n.starts_with("end:"), style.get(&i)) {
            (true, _) if n.contains("failed") || n.contains("e-stopped") => ("doublecircle", "red"),
            (true, _) => ("doublecircle", "darkgreen"),
            (_, Some(Actuation::DriveByDriver | Actuation::DriveByScript)) => ("box", "blue"),
            _ => ("box", "black"),
        };
        out.push_str(&format!(
            "  n{i} [label=\"{n}\", shape={shape}, color={color}];\n"
        ));
    }
    for ((f, t), causes) in edges {
        let label: Vec<String> = causes.into_iter().collect();
        out.push_str(&format!(
            "  n{f} -> n{t} [label=\"{}\"];\n",
            label.join("\\n")
        ));
    }
    out.push_str("}\n");
    out
}
