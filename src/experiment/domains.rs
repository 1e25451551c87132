//! The benchmark domains (docs/method.md) as grid models: n x n, start top-left,
//! goal bottom-right, obstacles at a density, one seed per model, every
//! model redrawn until its goal is reachable. Pure: seeds in, models out.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use implicit_goals_core::input::{GridInput, ModelInput};
use implicit_goals_core::sets::CandidateSet;
use implicit_goals_core::strategy::queries::QueryModel;

/// Robot slip on ordinary cells.
pub const ROBOT_SLIP: f64 = 0.1;
/// Robot slip on puddles.
pub const PUDDLE_SLIP: f64 = 0.5;

/// One of the four domains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Domain {
    /// Obstacles at random free cells.
    Maze,
    /// A wall row and column through the middle with one door per wall
    /// segment (one-way with probability 1/2), plus obstacles.
    #[value(name = "four_rooms")]
    FourRooms,
    /// `maze` plus puddles (slip 0.5 for the robot).
    Puddle,
    /// `maze` plus rock cells that each model draws as wall or free.
    Rocks,
}

impl Domain {
    /// The name used on the command line and in reports.
    pub fn name(self) -> &'static str {
        match self {
            Domain::Maze => "maze",
            Domain::FourRooms => "four_rooms",
            Domain::Puddle => "puddle",
            Domain::Rocks => "rocks",
        }
    }
}

/// Draws of one model at the requested density before it falls back to none.
const MAX_DRAWS: usize = 1000;

/// A generated instance: the robot model and the human models.
#[derive(Debug, Clone)]
pub struct Instance {
    /// Robot model (slip 0.1).
    pub robot: ModelInput,
    /// Human models (deterministic).
    pub humans: Vec<ModelInput>,
}

/// Draws an instance. The robot uses `seed`, human `i` uses `seed + 1 + i`;
/// rock positions (domain `rocks`) come from `seed` and are shared.
pub fn instance(domain: Domain, size: usize, humans: usize, density: f64, seed: u64) -> Instance {
    let size = size.max(2);
    let rocks = match domain {
        Domain::Rocks => {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x0005_eed0_f0c5);
            let mut cells = interior_cells(size);
            cells.shuffle(&mut rng);
            cells.truncate(((size * size) as f64 * density).round() as usize);
            cells
        }
        _ => Vec::new(),
    };
    let draw = |model_seed: u64, robot: bool| {
        let mut rng = ChaCha8Rng::seed_from_u64(model_seed);
        for attempt in 0.. {
            // Some densities leave no way through (a 3 x 3 four-rooms grid
            // has two free cells besides its doors): past that many draws,
            // the model goes without obstacles.
            let density = if attempt < MAX_DRAWS { density } else { 0.0 };
            let rows = draw_grid(domain, size, density, &rocks, &mut rng);
            if goal_reachable(&rows) {
                return grid_model(rows, robot);
            }
        }
        unreachable!("the draws go on until one reaches the goal")
    };
    Instance {
        robot: draw(seed, true),
        humans: (0..humans as u64)
            .map(|i| draw(seed.wrapping_add(1 + i), false))
            .collect(),
    }
}

fn interior_cells(size: usize) -> Vec<(usize, usize)> {
    (0..size)
        .flat_map(|r| (0..size).map(move |c| (r, c)))
        .filter(|&cell| cell != (0, 0) && cell != (size - 1, size - 1))
        .collect()
}

fn draw_grid(
    domain: Domain,
    size: usize,
    density: f64,
    rocks: &[(usize, usize)],
    rng: &mut ChaCha8Rng,
) -> Vec<Vec<char>> {
    let mut grid = vec![vec!['.'; size]; size];
    let mut doors = Vec::new();
    if domain == Domain::FourRooms && size >= 3 {
        let mid = size / 2;
        for (i, row) in grid.iter_mut().enumerate() {
            row[mid] = '#';
            if i == mid {
                row.iter_mut().for_each(|cell| *cell = '#');
            }
        }
        // One door in each of the four wall segments.
        let segments: [(bool, std::ops::Range<usize>); 4] = [
            (true, 0..mid),
            (true, mid + 1..size),
            (false, 0..mid),
            (false, mid + 1..size),
        ];
        for (in_row, range) in segments {
            if range.is_empty() {
                continue;
            }
            let at = rng.gen_range(range);
            let (r, c, arrows) = if in_row {
                (mid, at, ['v', '^'])
            } else {
                (at, mid, ['>', '<'])
            };
            grid[r][c] = if rng.gen_bool(0.5) {
                arrows[rng.gen_range(0..2)]
            } else {
                '.'
            };
            doors.push((r, c));
        }
    }
    for &(r, c) in rocks {
        if rng.gen_bool(0.5) {
            grid[r][c] = '#';
        }
    }
    let mut free: Vec<(usize, usize)> = interior_cells(size)
        .into_iter()
        .filter(|&(r, c)| grid[r][c] == '.' && !rocks.contains(&(r, c)) && !doors.contains(&(r, c)))
        .collect();
    free.shuffle(rng);
    let obstacles = ((size * size) as f64 * density).round() as usize;
    for &(r, c) in free.iter().take(obstacles) {
        grid[r][c] = '#';
    }
    if domain == Domain::Puddle {
        for &(r, c) in free.iter().skip(obstacles).take(obstacles) {
            grid[r][c] = '~';
        }
    }
    grid[0][0] = 'S';
    grid[size - 1][size - 1] = 'G';
    grid
}

/// Whether `G` is reachable from `S` moving N/E/S/W, doors forcing their way.
fn goal_reachable(grid: &[Vec<char>]) -> bool {
    let size = grid.len();
    let mut seen = vec![vec![false; size]; size];
    let mut stack = vec![(0usize, 0usize)];
    seen[0][0] = true;
    while let Some((r, c)) = stack.pop() {
        if grid[r][c] == 'G' {
            return true;
        }
        let moves: &[(isize, isize)] = match grid[r][c] {
            '>' => &[(0, 1)],
            '<' => &[(0, -1)],
            '^' => &[(-1, 0)],
            'v' => &[(1, 0)],
            _ => &[(0, 1), (0, -1), (1, 0), (-1, 0)],
        };
        for &(dr, dc) in moves {
            let (nr, nc) = (r as isize + dr, c as isize + dc);
            if nr < 0 || nc < 0 || nr >= size as isize || nc >= size as isize {
                continue;
            }
            let (nr, nc) = (nr as usize, nc as usize);
            if grid[nr][nc] != '#' && !seen[nr][nc] {
                seen[nr][nc] = true;
                stack.push((nr, nc));
            }
        }
    }
    false
}

fn grid_model(grid: Vec<Vec<char>>, robot: bool) -> ModelInput {
    ModelInput {
        grid: Some(GridInput {
            rows: grid
                .into_iter()
                .map(|row| row.into_iter().collect())
                .collect(),
            slip: Some(if robot { ROBOT_SLIP } else { 0.0 }),
            puddle_slip: Some(if robot { PUDDLE_SLIP } else { 0.0 }),
        }),
        ..ModelInput::default()
    }
}

/// A query model for measuring the strategy alone: the maximal sets are
/// the maximal independent sets of a random conflict graph over `n`
/// candidates (edge probability `density`), costs and priors uniform.
pub fn conflict_family(n: usize, density: f64, seed: u64) -> QueryModel {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut conflict = vec![0u64; n];
    for i in 0..n {
        for j in i + 1..n {
            if rng.gen_bool(density) {
                conflict[i] |= 1 << j;
                conflict[j] |= 1 << i;
            }
        }
    }
    // Bron-Kerbosch on the complement graph.
    fn extend(chosen: u64, open: u64, excluded: u64, conflict: &[u64], out: &mut Vec<u64>) {
        if open == 0 && excluded == 0 {
            out.push(chosen);
            return;
        }
        let (mut open, mut excluded) = (open, excluded);
        while open != 0 {
            let v = open.trailing_zeros() as usize;
            let compatible = !conflict[v] & !(1u64 << v);
            extend(
                chosen | 1 << v,
                open & compatible,
                excluded & compatible,
                conflict,
                out,
            );
            open &= !(1 << v);
            excluded |= 1 << v;
        }
    }
    let all = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
    let mut maximal = Vec::new();
    extend(0, all, 0, &conflict, &mut maximal);
    QueryModel {
        num_candidates: n,
        cost: vec![1.0; n],
        prior: vec![0.5; n],
        maximal: maximal.into_iter().map(CandidateSet::from_bits).collect(),
    }
}

#[cfg(test)]
mod tests {
    /// A density that leaves no way through still gives an instance.
    #[test]
    fn impossible_densities_fall_back_to_no_obstacles() {
        for domain in [
            Domain::Maze,
            Domain::FourRooms,
            Domain::Puddle,
            Domain::Rocks,
        ] {
            let drawn = instance(domain, 3, 2, 0.9, u64::MAX);
            assert_eq!(drawn.humans.len(), 2);
        }
    }

    use super::*;
    use implicit_goals_core::{SessionRequest, Task};

    #[test]
    fn instances_are_valid_and_deterministic() {
        for domain in [
            Domain::Maze,
            Domain::FourRooms,
            Domain::Puddle,
            Domain::Rocks,
        ] {
            for size in [4, 6, 8] {
                let a = instance(domain, size, 5, 0.1, 7);
                let b = instance(domain, size, 5, 0.1, 7);
                let rows = |m: &ModelInput| m.grid.as_ref().unwrap().rows.clone();
                assert_eq!(rows(&a.robot), rows(&b.robot));
                assert_eq!(rows(&a.humans[4]), rows(&b.humans[4]));
                let request = SessionRequest {
                    robot: a.robot,
                    humans: a.humans,
                    options: None,
                };
                Task::from_request(&request, &implicit_goals_core::SizeLimits::default())
                    .unwrap_or_else(|e| panic!("{} {size}: {e:?}", domain.name()));
            }
        }
    }

    #[test]
    fn four_rooms_has_its_walls_and_puddles_their_cells() {
        let rooms = instance(Domain::FourRooms, 8, 1, 0.0, 3);
        let rows = &rooms.robot.grid.as_ref().unwrap().rows;
        let wall_row: Vec<char> = rows[4].chars().collect();
        assert_eq!(
            wall_row.iter().filter(|&&c| c == '#').count(),
            6,
            "{rows:?}"
        );
        let puddles = instance(Domain::Puddle, 8, 1, 0.1, 3);
        let rows = &puddles.robot.grid.as_ref().unwrap().rows;
        assert!(rows.iter().any(|r| r.contains('~')), "{rows:?}");
    }
}
