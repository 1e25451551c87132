//! The forms of other tools (docs/api.md, Models) against our tabular form: a random
//! model written as a DRN file, as PRISM explicit files and as a gymnasium
//! `P` table reads back to the very problem its tabular form gives; broken
//! texts are 422s that point at the form's field and the line, never at a
//! field the client did not send, and never a panic. The tools themselves
//! write the models of `tests/import/`.

use std::fmt::Write;

use implicit_goals::request::{parse_session_request, RequestError};
use implicit_goals_core::{Budget, Planner, SizeLimits};
use proptest::prelude::*;
use serde_json::{json, Value};

/// A model over states `(0)` … `(n-1)`: start 0, goal n-1, per state its
/// actions `0`, `1`, … with outcomes (target, probability).
#[derive(Debug, Clone)]
struct Model {
    states: usize,
    actions: Vec<Vec<Vec<(usize, f64)>>>,
}

fn id(s: usize) -> String {
    format!("({s})")
}

/// Probabilities from weights, tiny ones included, summing to 1.
fn distribution(weights: &[f64]) -> Vec<f64> {
    let total: f64 = weights.iter().sum();
    weights.iter().map(|w| w / total).collect()
}

fn model() -> impl Strategy<Value = Model> {
    (2usize..7).prop_flat_map(model_of)
}

/// A robot model and a human model over the same states.
fn pair() -> impl Strategy<Value = (Model, Model)> {
    (2usize..7).prop_flat_map(|n| (model_of(n), model_of(n)))
}

fn model_of(n: usize) -> impl Strategy<Value = Model> {
    {
        let outcome = (0..n, prop_oneof![Just(1e-9), 0.001f64..1.0, Just(1.0)]);
        let action = prop::collection::vec(outcome, 1..4);
        let state = prop::collection::vec(action, 0..3);
        prop::collection::vec(state, n).prop_map(move |raw| {
            let mut actions: Vec<Vec<Vec<(usize, f64)>>> = raw
                .into_iter()
                .map(|state| {
                    state
                        .into_iter()
                        .map(|outcomes| {
                            let mut merged: Vec<(usize, f64)> = Vec::new();
                            for (t, w) in outcomes {
                                match merged.iter_mut().find(|(m, _)| *m == t) {
                                    Some((_, sum)) => *sum += w,
                                    None => merged.push((t, w)),
                                }
                            }
                            let weights: Vec<f64> = merged.iter().map(|(_, w)| *w).collect();
                            merged
                                .iter()
                                .zip(distribution(&weights))
                                .map(|((t, _), p)| (*t, p))
                                .collect()
                        })
                        .collect()
                })
                .collect();
            // A sure way forward keeps the goal reachable; goals have none.
            for (s, state) in actions.iter_mut().enumerate().take(n - 1) {
                state.push(vec![(s + 1, 1.0)]);
            }
            actions[n - 1].clear();
            Model { states: n, actions }
        })
    }
}

fn tabular(model: &Model, robot: bool) -> Value {
    let mut transitions = Vec::new();
    for (s, actions) in model.actions.iter().enumerate() {
        for (a, outcomes) in actions.iter().enumerate() {
            let outcomes: serde_json::Map<String, Value> =
                outcomes.iter().map(|(t, p)| (id(*t), json!(p))).collect();
            transitions.push(json!({"from": id(s), "action": a.to_string(), "outcomes": outcomes}));
        }
    }
    let mut value = json!({
        "start": id(0),
        "goals": [id(model.states - 1)],
        "transitions": transitions,
    });
    if robot {
        value["states"] = json!((0..model.states).map(id).collect::<Vec<_>>());
    }
    value
}

/// As Storm writes it: header, then per state its valuation comment and
/// its choices (a goal keeps a self-loop, as Storm gives every state one).
fn drn(model: &Model) -> Value {
    let mut text = String::from(
        "// Exported by storm\n// Original model type: MDP\n@type: MDP\n@value_type: double\n\
         @parameters\n\n@reward_models\n\n",
    );
    let choices: usize = model.actions.iter().map(|a| a.len().max(1)).sum();
    write!(
        text,
        "@nr_states\n{}\n@nr_choices\n{choices}\n@model\n",
        model.states
    )
    .unwrap();
    for (s, actions) in model.actions.iter().enumerate() {
        let labels = match s {
            0 => " init",
            _ if s == model.states - 1 => " goal",
            _ => "",
        };
        writeln!(text, "state {s}{labels}\n//[({s})]").unwrap();
        if actions.is_empty() {
            writeln!(text, "\taction __NOLABEL__\n\t\t{s} : 1").unwrap();
        }
        for (a, outcomes) in actions.iter().enumerate() {
            writeln!(text, "\taction {a}").unwrap();
            for (t, p) in outcomes {
                writeln!(text, "\t\t{t} : {p:?}").unwrap();
            }
        }
    }
    json!({ "drn": text })
}

fn prism(model: &Model) -> Value {
    let mut lines = Vec::new();
    let mut choices = 0;
    for (s, actions) in model.actions.iter().enumerate() {
        choices += actions.len();
        for (a, outcomes) in actions.iter().enumerate() {
            for (t, p) in outcomes {
                lines.push(format!("{s} {a} {t} {p:?}"));
            }
        }
    }
    let tra = format!(
        "{} {choices} {}\n{}\n",
        model.states,
        lines.len(),
        lines.join("\n")
    );
    let lab = format!(
        "0=\"init\" 1=\"deadlock\" 2=\"goal\"\n0: 0\n{}: 2\n",
        model.states - 1
    );
    let sta: String = std::iter::once("(s)".to_owned())
        .chain((0..model.states).map(|s| format!("{s}:({s})")))
        .collect::<Vec<_>>()
        .join("\n");
    json!({ "prism": { "tra": tra, "lab": lab, "sta": sta } })
}

fn gymnasium(model: &Model) -> Value {
    let goal = model.states - 1;
    let p: serde_json::Map<String, Value> = model
        .actions
        .iter()
        .enumerate()
        .map(|(s, actions)| {
            let actions: serde_json::Map<String, Value> = actions
                .iter()
                .enumerate()
                .map(|(a, outcomes)| {
                    let entries: Vec<Value> = outcomes
                        .iter()
                        .map(|(t, p)| json!([p, t, if *t == goal { 1.0 } else { 0.0 }, *t == goal]))
                        .collect();
                    (a.to_string(), json!(entries))
                })
                .collect();
            (s.to_string(), json!(actions))
        })
        .collect();
    let states: Vec<String> = (0..model.states).map(id).collect();
    json!({ "gymnasium": { "P": p, "start": 0, "states": states } })
}

/// The problem a request gives, as the analysis sees it.
fn analysis_of(request: &Value) -> String {
    let (_, problem) = parse_session_request(
        &serde_json::to_vec(request).unwrap(),
        &SizeLimits::default(),
    )
    .unwrap_or_else(|e| panic!("{e:?} for {request}"));
    let planner = Planner::analyze(problem, Budget::default(), &mut |_, _, _| Ok(())).unwrap();
    format!("{:?}", planner.analysis())
}

fn errors_of(request: &Value) -> Vec<(String, String)> {
    match parse_session_request(
        &serde_json::to_vec(request).unwrap(),
        &SizeLimits::default(),
    ) {
        Err(RequestError::Invalid(errors)) => {
            errors.into_iter().map(|e| (e.pointer, e.message)).collect()
        }
        Err(RequestError::Syntax(s)) => panic!("syntax: {s}"),
        Ok(_) => Vec::new(),
    }
}

/// Random edits of a text: cut a range, repeat a line, or put a character in.
fn mutate(text: &str, edit: (u8, usize, usize, char)) -> String {
    let chars: Vec<char> = text.chars().collect();
    let (kind, a, b, c) = edit;
    let (a, b) = (a % (chars.len() + 1), b % (chars.len() + 1));
    let (from, to) = (a.min(b), a.max(b));
    match kind % 3 {
        0 => chars[..from].iter().chain(&chars[to..]).collect(),
        1 => {
            let lines: Vec<&str> = text.lines().collect();
            let mut lines: Vec<&str> = lines.clone();
            if !lines.is_empty() {
                let line = lines[a % lines.len()];
                lines.insert(b % lines.len(), line);
            }
            lines.join("\n")
        }
        _ => chars[..from]
            .iter()
            .chain(std::iter::once(&c))
            .chain(&chars[from..])
            .collect(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn every_form_reads_back_to_the_tabular_problem((robot, human) in pair()) {
        let expected = analysis_of(&json!({"robot": tabular(&robot, true), "humans": [tabular(&human, false)]}));
        for form in [drn, prism, gymnasium] {
            let request = json!({"robot": form(&robot), "humans": [form(&human)]});
            prop_assert_eq!(&analysis_of(&request), &expected);
        }
    }

    #[test]
    fn broken_texts_point_at_their_field(
        model in model(),
        edit in (any::<u8>(), any::<usize>(), any::<usize>(), prop::char::range(' ', '~')),
        which in 0usize..4,
    ) {
        let robot = tabular(&model, true);
        let (human, field) = match which {
            0 => {
                let text = drn(&model)["drn"].as_str().unwrap().to_owned();
                (json!({"drn": mutate(&text, edit)}), "/humans/0/drn")
            }
            1 => {
                let mut form = prism(&model);
                let text = form["prism"]["tra"].as_str().unwrap().to_owned();
                form["prism"]["tra"] = json!(mutate(&text, edit));
                (form, "/humans/0/prism")
            }
            2 => {
                let mut form = prism(&model);
                let text = form["prism"]["lab"].as_str().unwrap().to_owned();
                form["prism"]["lab"] = json!(mutate(&text, edit));
                (form, "/humans/0/prism")
            }
            _ => {
                let mut form = prism(&model);
                let text = form["prism"]["sta"].as_str().unwrap().to_owned();
                form["prism"]["sta"] = json!(mutate(&text, edit));
                (form, "/humans/0/prism")
            }
        };
        // Nothing panics, and every error is the form's (no pointer into a
        // field the client never sent).
        for (pointer, message) in errors_of(&json!({"robot": robot, "humans": [human]})) {
            prop_assert!(pointer.starts_with(field), "{} {}", pointer, message);
        }
    }
}

fn corridor_drn() -> String {
    drn(&Model {
        states: 3,
        actions: vec![vec![vec![(1, 0.5), (2, 0.5)]], vec![vec![(2, 1.0)]], vec![]],
    })["drn"]
        .as_str()
        .unwrap()
        .to_owned()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn drn_errors_give_the_line_and_what_was_expected() {
    let text = corridor_drn();
    let broken = text.replacen("\t\t2 : 0.5", "\t\t2 : half", 1);
    let line = line_of(&broken, "half");
    let errors = errors_of(&json!({"robot": {"drn": broken}, "humans": [{"drn": text}]}));
    assert_eq!(
        errors,
        vec![(
            "/robot/drn".into(),
            format!("line {line}: expected `target : probability`, got \"2 : half\"")
        )]
    );
    // A distribution that does not sum to 1 is the action's line.
    let short = text.replacen("\t\t2 : 0.5", "\t\t2 : 0.25", 1);
    let errors =
        errors_of(&json!({"robot": {"drn": text.clone()}, "humans": [{"drn": short.clone()}]}));
    let action = line_of(&short, "action 0");
    assert_eq!(errors.len(), 1);
    assert_eq!(errors[0].0, "/humans/0/drn");
    assert!(
        errors[0]
            .1
            .starts_with(&format!("line {action}: probabilities must sum to 1")),
        "{:?}",
        errors
    );
    // A type that is neither MDP nor DTMC.
    let ctmc = text.replace("@type: MDP", "@type: CTMC");
    let errors = errors_of(&json!({"robot": {"drn": ctmc}, "humans": [{"drn": text.clone()}]}));
    assert_eq!(
        errors,
        vec![(
            "/robot/drn".into(),
            "line 3: expected @type MDP or DTMC, got \"CTMC\"".into()
        )]
    );
    // A human state the robot lacks.
    let foreign = text.replace("//[(1)]", "//[(9)]");
    let errors =
        errors_of(&json!({"robot": {"drn": text.clone()}, "humans": [{"drn": foreign.clone()}]}));
    let line = line_of(&foreign, "state 1");
    assert_eq!(
        errors,
        vec![(
            "/humans/0/drn".into(),
            format!("line {line}: state \"(9)\" is not a state of the robot model")
        )]
    );
    // A goal label that no state carries.
    let errors = errors_of(
        &json!({"robot": {"drn": text.clone(), "goal_label": "done"}, "humans": [{"drn": text.clone()}]}),
    );
    assert_eq!(
        errors,
        vec![(
            "/robot/drn".into(),
            "no state carries the goal label \"done\"".into()
        )]
    );
}

#[test]
fn prism_errors_give_the_file_and_the_line() {
    let form = prism(&Model {
        states: 3,
        actions: vec![vec![vec![(1, 0.5), (2, 0.5)]], vec![vec![(2, 1.0)]], vec![]],
    });
    let mut broken = form.clone();
    broken["prism"]["tra"] = json!(form["prism"]["tra"]
        .as_str()
        .unwrap()
        .replace("0 0 2 0.5", "0 0 7 0.5"));
    let errors = errors_of(&json!({"robot": broken, "humans": [form.clone()]}));
    assert_eq!(
        errors,
        vec![(
            "/robot/prism/tra".into(),
            "line 3: state 7 does not exist: the model has 3 states".into()
        )]
    );
    let mut unlabelled = form.clone();
    unlabelled["prism"]["lab"] = json!("0=\"init\" 1=\"deadlock\" 2=\"goal\"\n2: 2\n");
    let errors = errors_of(&json!({"robot": unlabelled, "humans": [form.clone()]}));
    assert_eq!(
        errors,
        vec![(
            "/robot/prism/lab".into(),
            "no state is labelled `init`".into()
        )]
    );
}

#[test]
fn imported_forms_are_held_to_the_limits_before_parsing() {
    let text = corridor_drn();
    let limits = SizeLimits {
        import_bytes: 100,
        ..SizeLimits::default()
    };
    let body = json!({"robot": {"drn": text.clone()}, "humans": [{"drn": text.clone()}]});
    let Err(RequestError::Invalid(errors)) =
        parse_session_request(&serde_json::to_vec(&body).unwrap(), &limits)
    else {
        panic!("over the limit")
    };
    assert_eq!(errors[0].pointer, "/robot/drn");
    assert!(errors[0].message.starts_with("at most 100 bytes of text"));
    let limits = SizeLimits {
        states: 2,
        ..SizeLimits::default()
    };
    let Err(RequestError::Invalid(errors)) =
        parse_session_request(&serde_json::to_vec(&body).unwrap(), &limits)
    else {
        panic!("over the limit")
    };
    let line = line_of(&text, "@nr_states") + 1;
    assert_eq!(
        errors[0].message,
        format!("line {line}: at most 2 states, the model has 3")
    );
}

#[test]
fn a_model_has_one_form() {
    let text = corridor_drn();
    let errors = errors_of(
        &json!({"robot": {"drn": text.clone(), "states": ["a"]}, "humans": [{"drn": text.clone()}]}),
    );
    assert_eq!(
        errors,
        vec![(
            "/robot/states".into(),
            "a `drn` model takes no `states`: the tool's form defines it".into()
        )]
    );
    let errors = errors_of(
        &json!({"robot": {"drn": text.clone(), "prism": {"tra": "", "lab": ""}}, "humans": [{"drn": text.clone()}]}),
    );
    assert_eq!(errors[0].0, "/robot/prism");
    let errors = errors_of(
        &json!({"robot": {"states": ["a"], "start": "a", "goals": ["a"], "transitions": [], "goal_label": "g"}, "humans": [{"drn": text}]}),
    );
    assert_eq!(errors[0].0, "/robot/goal_label");
}
