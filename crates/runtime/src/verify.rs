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
use foldhash::fast::FixedState;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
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

/// The reachable graph: its states in discovery order (breadth first, so a state's
/// parent is on a shortest path from a start), each one's successors with the event
/// sets leading there, and its parent; states are named by their index in `order`.
struct Graph<S> {
    order: Vec<S>,
    edges: Vec<Vec<(Events, usize)>>,
    parent: Vec<Option<(usize, Events)>>,
}

fn explore<A: Checkable>(a: &A) -> Graph<A::State> {
    let mut g = Graph {
        order: Vec::new(),
        edges: Vec::new(),
        parent: Vec::new(),
    };
    // Indices instead of a map keyed by state for the passes below: one lookup per
    // transition here, none after (an ordered map's lookups were half the checker's time).
    let mut index: HashMap<A::State, usize, FixedState> = HashMap::default();
    let mut visit = |g: &mut Graph<A::State>, s: A::State, parent| {
        *index.entry(s).or_insert_with(|| {
            g.order.push(s);
            g.parent.push(parent);
            g.order.len() - 1
        })
    };
    for s in a.initial() {
        visit(&mut g, s, None);
    }
    let mut next = 0;
    while next < g.order.len() {
        let s = g.order[next];
        let mut out = Vec::new();
        for events in a.inputs(s).subsets() {
            let t = visit(&mut g, a.next(s, events), Some((next, events)));
            out.push((events, t));
        }
        g.edges.push(out);
        next += 1;
    }
    g
}

impl<S: Copy> Graph<S> {
    /// Which states hold, over the edges whose event set passes `allowed`: `from` holds
    /// if `target(from, to)` for one of its edges, or if `through(from, to)` and `to`
    /// holds. One backward pass over the graph (each edge once), where asking every
    /// state for its reachable set was quadratic in the states:
    /// `config/procedures/hour.toml` (twenty steps) took over 10 s to verify in the
    /// fuzz build, a libFuzzer timeout.
    fn reaching(
        &self,
        allowed: impl Fn(Events) -> bool,
        target: impl Fn(usize, usize) -> bool,
        through: impl Fn(usize, usize) -> bool,
    ) -> Vec<bool> {
        let mut good = vec![false; self.order.len()];
        let mut back: Vec<Vec<usize>> = vec![Vec::new(); self.order.len()];
        let mut queue = VecDeque::new();
        for (i, out) in self.edges.iter().enumerate() {
            for &(e, j) in out {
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

    fn trace(&self, to: usize, describe: impl Fn(S) -> String) -> Vec<String> {
        let mut lines = vec![format!("at {}", describe(self.order[to]))];
        let mut i = to;
        while let Some((p, e)) = self.parent[i] {
            lines.push(format!("{} --[{e}]-->", describe(self.order[p])));
            i = p;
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
    let ended: Vec<bool> = g.order.iter().map(|&s| a.ended(s)).collect();

    // A state has no deadlock if ordinary events take it to another position: through
    // states of its own position, to one with an ordinary edge out of that position.
    let position: Vec<String> = g.order.iter().map(|&s| a.position(s)).collect();
    let moves = g.reaching(
        ordinary,
        |i, j| position[i] != position[j],
        |i, j| position[i] == position[j],
    );
    let deadlock = (0..g.order.len()).find(|&i| !ended[i] && !moves[i]);
    checks.push(verdict(
        "no_deadlock",
        deadlock.map(|i| g.trace(i, describe)),
    ));

    // A state always ends if it has ended or calm events lead it to an end.
    let ends = g.reaching(calm, |_, j| ended[j], |_, _| true);
    let stuck = (0..g.order.len()).find(|&i| !ended[i] && !ends[i]);
    checks.push(verdict("always_ends", stuck.map(|i| g.trace(i, describe))));

    let braked = |i: usize| ended[i] && a.actuation(g.order[i]) == Actuation::Brake;
    let mut fatal = None;
    'states: for (i, out) in g.edges.iter().enumerate() {
        if ended[i] && !braked(i) {
            fatal = Some(g.trace(i, describe));
            break;
        }
        for &(e, j) in out {
            let ended_left = ended[i] && position[j] != position[i];
            if (e.iter().any(emergency) && !braked(j)) || ended_left {
                let mut trace = g.trace(i, describe);
                trace.push(format!("--[{e}]--> {}", describe(g.order[j])));
                fatal = Some(trace);
                break 'states;
            }
        }
    }
    checks.push(verdict("fatal_brakes", fatal));

    let unsourced = g
        .order
        .iter()
        .position(|&s| a.actuation(s) == Actuation::DriveByDriver && !a.driver_live(s));
    checks.push(verdict(
        "live_source",
        unsourced.map(|i| g.trace(i, describe)),
    ));

    let mut positions: Vec<String> = Vec::new();
    for p in position {
        if !positions.contains(&p) {
            positions.push(p);
        }
    }
    Verdict {
        states: g.order.len(),
        transitions: g.edges.iter().map(Vec::len).sum(),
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
    for (&s, out) in g.order.iter().zip(&g.edges) {
        let from = id(a.position(s), &mut nodes);
        style.insert(from, a.actuation(s));
        for &(e, j) in out {
            let to = id(a.position(g.order[j]), &mut nodes);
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
