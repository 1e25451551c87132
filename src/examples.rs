//! The bundled examples (the museum and the grid of `examples/`), embedded
//! in the binary for the faces that offer them: the page's picker and the
//! MCP `create_session` tool.

use std::sync::OnceLock;

/// An example: its name, robot model and human models (JSON texts).
pub struct Example {
    /// Its name.
    pub name: &'static str,
    /// The robot's model.
    pub robot: &'static str,
    /// A JSON array of human models.
    pub humans: &'static str,
}

/// Every bundled example.
pub const EXAMPLES: &[Example] = &[
    Example {
        name: "museum",
        robot: include_str!("../examples/museum/robot.json"),
        humans: include_str!("../examples/museum/humans.json"),
    },
    Example {
        name: "grid",
        robot: include_str!("../examples/grid/robot.json"),
        humans: include_str!("../examples/grid/humans.json"),
    },
];

/// The example called `name`.
pub fn example(name: &str) -> Option<&'static Example> {
    EXAMPLES.iter().find(|example| example.name == name)
}

/// Every example as one JSON object: `{"museum": {"robot", "humans"}, …}`.
pub fn examples_json() -> &'static str {
    static JSON: OnceLock<String> = OnceLock::new();
    JSON.get_or_init(|| {
        let entries: Vec<String> = EXAMPLES
            .iter()
            .map(|e| {
                format!(
                    r#""{}": {{"robot": {}, "humans": {}}}"#,
                    e.name, e.robot, e.humans
                )
            })
            .collect();
        format!("{{{}}}", entries.join(", "))
    })
}

/// The planner of example `name`, computed under `budget`: what unit tests
/// render from.
#[cfg(test)]
pub fn example_planner(
    name: &str,
    budget: implicit_goals_core::Budget,
) -> implicit_goals_core::Planner {
    let example = example(name).expect("a bundled example");
    let body = format!(
        r#"{{"robot": {}, "humans": {}}}"#,
        example.robot, example.humans
    );
    let limits = implicit_goals_core::SizeLimits::default();
    let (_, task) = crate::request::parse_session_request(body.as_bytes(), &limits)
        .expect("a bundled example is valid");
    implicit_goals_core::Planner::analyze(task, budget, &mut |_, _, _| Ok(()))
        .expect("a bundled example computes")
}
