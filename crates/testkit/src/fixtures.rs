//! Request bodies the tests post: the bundled examples and generated grids.

use serde_json::{json, Value};

/// `robot.json` and `humans.json` of an example directory as one body.
fn example(robot: &str, humans: &str) -> Value {
    let robot: Value = serde_json::from_str(robot).expect("the example's robot parses");
    let humans: Value = serde_json::from_str(humans).expect("the example's humans parse");
    json!({"robot": robot, "humans": humans})
}

/// The museum example of `examples/museum` as a request body.
pub fn museum() -> Value {
    example(
        include_str!("../../../examples/museum/robot.json"),
        include_str!("../../../examples/museum/humans.json"),
    )
}

/// The grid example of `examples/grid` as a request body.
pub fn grid() -> Value {
    example(
        include_str!("../../../examples/grid/robot.json"),
        include_str!("../../../examples/grid/humans.json"),
    )
}

/// An open n x n grid whose one human model believes in a single route
/// along the top row and the right column: 2n - 3 jointly achievable
/// candidates, a product search that grows with n (a tenth of a second at
/// n = 20 on 2 cores).
pub fn heavy(n: usize) -> Value {
    let mut robot = vec![vec!['.'; n]; n];
    robot[0][0] = 'S';
    robot[n - 1][n - 1] = 'G';
    let mut human = vec![vec!['#'; n]; n];
    human[0].iter_mut().for_each(|cell| *cell = '.');
    for row in human.iter_mut() {
        row[n - 1] = '.';
    }
    human[0][0] = 'S';
    human[n - 1][n - 1] = 'G';
    let rows = |g: &Vec<Vec<char>>| {
        g.iter()
            .map(|r| r.iter().collect::<String>())
            .collect::<Vec<_>>()
    };
    json!({
        "robot": {"grid": {"rows": rows(&robot), "slip": 0.1}},
        "humans": [{"grid": {"rows": rows(&human)}}]
    })
}
