//! The grid form of a model (docs/api.md, Models): cells, slip, puddles and one-way doors.

use super::mdp::{Mdp, MdpBuilder};

/// One cell of a grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Cell {
    /// `.` (also `S`, `G` keep their role in [`Grid`]).
    Free,
    /// `#`
    Wall,
    /// `~`: free, with the puddle slip.
    Puddle,
    /// `>` `<` `^` `v`: every action moves one cell this way, without slip.
    Door(Direction),
}

/// A compass move; the action names are `N`, `E`, `S`, `W`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Up a row.
    North,
    /// Right a column.
    East,
    /// Down a row.
    South,
    /// Left a column.
    West,
}

impl Direction {
    /// The four actions in their fixed order.
    pub const ALL: [Direction; 4] = [
        Direction::North,
        Direction::East,
        Direction::South,
        Direction::West,
    ];

    fn name(self) -> &'static str {
        match self {
            Direction::North => "N",
            Direction::East => "E",
            Direction::South => "S",
            Direction::West => "W",
        }
    }

    fn perpendicular(self) -> [Direction; 2] {
        match self {
            Direction::North | Direction::South => [Direction::East, Direction::West],
            Direction::East | Direction::West => [Direction::North, Direction::South],
        }
    }
}

/// A parsed grid, before it becomes an MDP.
#[derive(Debug, Clone)]
pub struct Grid {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Cells in row-major order.
    pub cells: Vec<Cell>,
    /// Row-major index of the `S` cell.
    pub start: usize,
    /// Row-major indices of the `G` cells.
    pub goals: Vec<usize>,
    /// Slip on ordinary cells.
    pub slip: f64,
    /// Slip on puddles.
    pub puddle_slip: f64,
}

/// Why a grid's rows are not a grid; `row` is the offending row if any.
#[derive(Debug, Clone, PartialEq)]
pub struct GridError {
    /// The row at fault, or `None` for the grid as a whole.
    pub row: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl Grid {
    /// Parses rows of cell characters. O(cells).
    pub fn parse(rows: &[String], slip: f64, puddle_slip: f64) -> Result<Grid, Vec<GridError>> {
        let mut errors = Vec::new();
        if rows.is_empty() {
            errors.push(GridError {
                row: None,
                message: "a grid needs at least one row".into(),
            });
            return Err(errors);
        }
        let cols = rows[0].chars().count();
        if cols == 0 {
            errors.push(GridError {
                row: Some(0),
                message: "a row needs at least one cell".into(),
            });
        }
        let mut cells = Vec::with_capacity(rows.len() * cols);
        let mut starts = Vec::new();
        let mut goals = Vec::new();
        for (r, row) in rows.iter().enumerate() {
            let len = row.chars().count();
            if len != cols {
                errors.push(GridError {
                    row: Some(r),
                    message: format!("row has {len} cells, row 0 has {cols}"),
                });
                continue;
            }
            for (c, ch) in row.chars().enumerate() {
                let cell = match ch {
                    '.' => Cell::Free,
                    'S' => {
                        starts.push(r * cols + c);
                        Cell::Free
                    }
                    'G' => {
                        goals.push(r * cols + c);
                        Cell::Free
                    }
                    '#' => Cell::Wall,
                    '~' => Cell::Puddle,
                    '>' => Cell::Door(Direction::East),
                    '<' => Cell::Door(Direction::West),
                    '^' => Cell::Door(Direction::North),
                    'v' => Cell::Door(Direction::South),
                    other => {
                        errors.push(GridError {
                            row: Some(r),
                            message: format!(
                                "unknown cell {other:?} at column {c}; cells are . # S G ~ > < ^ v"
                            ),
                        });
                        Cell::Free
                    }
                };
                cells.push(cell);
            }
        }
        match starts.len() {
            1 => {}
            0 => errors.push(GridError {
                row: None,
                message: "the grid has no start cell `S`".into(),
            }),
            n => errors.push(GridError {
                row: None,
                message: format!("the grid has {n} start cells `S`; it needs exactly one"),
            }),
        }
        if goals.is_empty() {
            errors.push(GridError {
                row: None,
                message: "the grid has no goal cell `G`".into(),
            });
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        Ok(Grid {
            rows: rows.len(),
            cols,
            cells,
            start: starts[0],
            goals,
            slip,
            puddle_slip,
        })
    }

    /// The state id of a row-major cell index: `r{row}c{col}`.
    pub fn state_id(&self, cell: usize) -> String {
        format!("r{}c{}", cell / self.cols, cell % self.cols)
    }

    /// The label of a row-major cell index: `row R, column C`.
    pub fn state_label(&self, cell: usize) -> String {
        format!("row {}, column {}", cell / self.cols, cell % self.cols)
    }

    /// Where each move from `(r, c)` ends, in the order of
    /// [`Direction::ALL`]: the cell itself at the border or a wall.
    fn moves(&self, r: usize, c: usize) -> [usize; 4] {
        let cell = r * self.cols + c;
        let to = |next: usize| {
            if self.cells[next] == Cell::Wall {
                cell
            } else {
                next
            }
        };
        [
            if r > 0 { to(cell - self.cols) } else { cell },
            if c + 1 < self.cols {
                to(cell + 1)
            } else {
                cell
            },
            if r + 1 < self.rows {
                to(cell + self.cols)
            } else {
                cell
            },
            if c > 0 { to(cell - 1) } else { cell },
        ]
    }

    /// The MDP of this grid: actions N, E, S, W on every free non-goal cell.
    /// O(cells).
    pub fn to_mdp(&self) -> Mdp {
        let n = self.rows * self.cols;
        let mut is_goal = vec![false; n];
        for &g in &self.goals {
            is_goal[g] = true;
        }
        // At most three outcomes an action where it slips, one elsewhere.
        let (mut actions, mut most_outcomes) = (0, 0);
        for (cell, &goal) in self.cells.iter().zip(&is_goal) {
            let slip = match cell {
                Cell::Wall => continue,
                _ if goal => continue,
                Cell::Door(_) => 0.0,
                Cell::Puddle => self.puddle_slip,
                Cell::Free => self.slip,
            };
            actions += 4;
            most_outcomes += if slip > 0.0 { 12 } else { 4 };
        }
        let mut builder = MdpBuilder::with_capacity(
            n,
            self.start as u32,
            is_goal.clone(),
            actions,
            most_outcomes,
        );
        let mut outcomes: Vec<(u32, f64)> = Vec::with_capacity(3);
        // Interned at the first cell with actions, in the order the names
        // are first used there: the same table as naming each action.
        let mut names: Option<[u32; 4]> = None;
        for (cell, &goal) in is_goal.iter().enumerate() {
            let kind = self.cells[cell];
            if kind != Cell::Wall && !goal {
                let moves = self.moves(cell / self.cols, cell % self.cols);
                let step = |dir: Direction| moves[dir as usize];
                let ids =
                    *names.get_or_insert_with(|| Direction::ALL.map(|d| builder.name_id(d.name())));
                for (dir, id) in Direction::ALL.into_iter().zip(ids) {
                    outcomes.clear();
                    match kind {
                        Cell::Door(forced) => outcomes.push((step(forced) as u32, 1.0)),
                        _ => {
                            let slip = if kind == Cell::Puddle {
                                self.puddle_slip
                            } else {
                                self.slip
                            };
                            add_outcome(&mut outcomes, step(dir), 1.0 - slip);
                            for side in dir.perpendicular() {
                                add_outcome(&mut outcomes, step(side), slip / 2.0);
                            }
                        }
                    }
                    builder.named_action(id, outcomes.iter().copied());
                }
            }
            builder.end_state();
        }
        builder.finish()
    }
}

/// Adds probability mass to a target, merging outcomes on the same cell and
/// dropping zero mass (a slip of 0 has no perpendicular outcomes).
fn add_outcome(outcomes: &mut Vec<(u32, f64)>, target: usize, prob: f64) {
    if prob <= 0.0 {
        return;
    }
    match outcomes.iter_mut().find(|(t, _)| *t == target as u32) {
        Some((_, p)) => *p += prob,
        None => outcomes.push((target as u32, prob)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str], slip: f64) -> Grid {
        let rows: Vec<String> = rows.iter().map(|r| r.to_string()).collect();
        Grid::parse(&rows, slip, 0.5).unwrap()
    }

    fn outcomes_of(mdp: &Mdp, cell: u32, action: usize) -> Vec<(u32, f64)> {
        let a = mdp.actions(cell).start + action;
        mdp.outcomes(a)
            .map(|o| (mdp.outcome_target[o], mdp.outcome_prob[o]))
            .collect()
    }

    #[test]
    fn slip_splits_perpendicular_and_merges_walls() {
        let g = grid(&["S.", "#G"], 0.2);
        let mdp = g.to_mdp();
        // From r0c0 moving E: 0.8 to r0c1, 0.1 N (off grid: stay), 0.1 S (wall: stay).
        let east = outcomes_of(&mdp, 0, 1);
        assert_eq!(east.len(), 2);
        assert_eq!(east[0].0, 1);
        assert!((east[0].1 - 0.8).abs() < 1e-12);
        assert_eq!(east[1].0, 0);
        assert!((east[1].1 - 0.2).abs() < 1e-12);
        // Walls and goals have no actions.
        assert!(mdp.actions(2).is_empty());
        assert!(mdp.actions(3).is_empty());
    }

    #[test]
    fn doors_force_their_direction_without_slip() {
        let g = grid(&["S>.G"], 0.3);
        let mdp = g.to_mdp();
        for action in 0..4 {
            assert_eq!(outcomes_of(&mdp, 1, action), vec![(2, 1.0)]);
        }
    }

    #[test]
    fn puddles_use_their_own_slip() {
        let rows: Vec<String> = ["S~.", "..G"].iter().map(|r| r.to_string()).collect();
        let g = Grid::parse(&rows, 0.0, 0.5).unwrap();
        let mdp = g.to_mdp();
        // From the puddle r0c1 moving S: 0.5 to r1c1, 0.25 E, 0.25 W.
        let south = outcomes_of(&mdp, 1, 2);
        assert_eq!(south, vec![(4, 0.5), (2, 0.25), (0, 0.25)]);
        // From an ordinary cell with slip 0 there is one outcome.
        assert_eq!(outcomes_of(&mdp, 0, 1), vec![(1, 1.0)]);
    }

    #[test]
    fn rejects_bad_grids() {
        let parse = |rows: &[&str]| {
            let rows: Vec<String> = rows.iter().map(|r| r.to_string()).collect();
            Grid::parse(&rows, 0.0, 0.5)
        };
        assert!(parse(&[]).is_err());
        assert!(parse(&["S.", "G"]).unwrap_err()[0].row == Some(1));
        assert!(parse(&["..", ".G"]).unwrap_err()[0]
            .message
            .contains("no start"));
        assert!(parse(&["SS", ".G"]).unwrap_err()[0]
            .message
            .contains("2 start"));
        assert!(parse(&["S.", ".."]).unwrap_err()[0]
            .message
            .contains("no goal"));
        assert!(parse(&["Sx", ".G"]).unwrap_err()[0]
            .message
            .contains("unknown cell"));
    }

    /// The model by the definition: each move by row and column arithmetic,
    /// each action named as it is added.
    fn by_definition(g: &Grid) -> Mdp {
        let n = g.rows * g.cols;
        let is_goal: Vec<bool> = (0..n).map(|c| g.goals.contains(&c)).collect();
        let step = |cell: usize, dir: Direction| {
            let (dr, dc) = match dir {
                Direction::North => (-1, 0),
                Direction::East => (0, 1),
                Direction::South => (1, 0),
                Direction::West => (0, -1),
            };
            let r = (cell / g.cols) as isize + dr;
            let c = (cell % g.cols) as isize + dc;
            if r < 0 || c < 0 || r >= g.rows as isize || c >= g.cols as isize {
                return cell;
            }
            let next = r as usize * g.cols + c as usize;
            if g.cells[next] == Cell::Wall {
                cell
            } else {
                next
            }
        };
        let mut builder = MdpBuilder::new(n, g.start as u32, is_goal.clone());
        for (cell, &goal) in is_goal.iter().enumerate() {
            let kind = g.cells[cell];
            if kind != Cell::Wall && !goal {
                for dir in Direction::ALL {
                    let mut outcomes = Vec::new();
                    match kind {
                        Cell::Door(forced) => outcomes.push((step(cell, forced) as u32, 1.0)),
                        _ => {
                            let slip = if kind == Cell::Puddle {
                                g.puddle_slip
                            } else {
                                g.slip
                            };
                            add_outcome(&mut outcomes, step(cell, dir), 1.0 - slip);
                            for side in dir.perpendicular() {
                                add_outcome(&mut outcomes, step(cell, side), slip / 2.0);
                            }
                        }
                    }
                    builder.action(dir.name(), outcomes);
                }
            }
            builder.end_state();
        }
        builder.finish()
    }

    proptest::proptest! {
        #[test]
        fn the_model_is_the_one_by_definition(
            rows in 1usize..7,
            cols in 1usize..7,
            cells in proptest::collection::vec(0usize..8, 49),
            slip in proptest::sample::select(vec![0.0, 0.1, 0.5, 1.0]),
            puddle_slip in proptest::sample::select(vec![0.0, 0.3]),
        ) {
            let mut text: Vec<String> = (0..rows)
                .map(|r| (0..cols).map(|c| ".#~><^v.".as_bytes()[cells[r * cols + c]] as char).collect())
                .collect();
            let mut set = |at: usize, ch: char| {
                let (r, c) = (at / cols, at % cols);
                text[r].replace_range(c..c + 1, &ch.to_string());
            };
            set(0, 'S');
            if rows * cols > 1 {
                set(rows * cols - 1, 'G');
            } else {
                return Ok(());
            }
            let g = Grid::parse(&text, slip, puddle_slip).unwrap();
            proptest::prop_assert_eq!(g.to_mdp(), by_definition(&g));
        }
    }
}
