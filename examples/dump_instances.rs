//! Writes benchmark instances (docs/method.md, The paper's experiment) as `robot.json` and `humans.json`
//! pairs for the command line, so that two builds can be timed on the same
//! inputs: `cargo run --release --example dump_instances -- DIR DOMAIN SIZE HUMANS COUNT SEED`.

use implicit_goals::experiment::domains::{instance, Domain};
use implicit_goals_core::input::ModelInput;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [dir, domain, size, humans, count, seed] = args.as_slice() else {
        eprintln!("usage: dump_instances DIR DOMAIN SIZE HUMANS COUNT SEED");
        std::process::exit(2);
    };
    let domain = match domain.as_str() {
        "maze" => Domain::Maze,
        "four_rooms" => Domain::FourRooms,
        "puddle" => Domain::Puddle,
        "rocks" => Domain::Rocks,
        other => panic!("unknown domain {other}"),
    };
    let parse = |s: &str| s.parse::<u64>().expect("a number");
    let (size, humans, count, seed) = (parse(size), parse(humans), parse(count), parse(seed));
    std::fs::create_dir_all(dir).expect("a directory");
    for t in 0..count {
        // The same seeds as `bench`.
        let drawn = instance(
            domain,
            size as usize,
            humans as usize,
            0.1,
            seed + 1_000_003 * t,
        );
        let write = |name: &str, json: String| {
            std::fs::write(format!("{dir}/{t}-{name}.json"), json).expect("writable");
        };
        let grid = |model: &ModelInput| {
            let grid = model.grid.as_ref().expect("bench models are grids");
            serde_json::json!({"grid": {
                "rows": grid.rows, "slip": grid.slip, "puddle_slip": grid.puddle_slip,
            }})
        };
        write("robot", grid(&drawn.robot).to_string());
        let humans: Vec<_> = drawn.humans.iter().map(grid).collect();
        write("humans", serde_json::Value::from(humans).to_string());
    }
}
