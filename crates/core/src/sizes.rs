//! The size limits of one request, checked before anything else is
//! validated, so an oversized model is rejected in one pass over its input.

use super::fields::{pointer_join, FieldError};
use super::input::{ModelInput, SessionRequest};

/// Longest state id, in characters.
pub const MAX_ID_CHARS: usize = 128;

/// Size limits of one request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SizeLimits {
    /// States per model, grid cells included: past the default, one
    /// dominator pass or product model no longer fits a request's budget.
    pub states: usize,
    /// Transitions per tabular model.
    pub transitions: usize,
    /// Outcomes per transition.
    pub outcomes: usize,
    /// Human models per request.
    pub humans: usize,
    /// Bytes of one text of another tool's form (a DRN file, a `.tra`).
    pub import_bytes: usize,
}

impl Default for SizeLimits {
    fn default() -> Self {
        SizeLimits {
            states: 1_000_000,
            transitions: 4_000_000,
            outcomes: 10_000,
            humans: 10_000,
            import_bytes: 64 * 1024 * 1024,
        }
    }
}

impl SizeLimits {
    /// No limits: for requests accepted before (limits may have changed since).
    pub const NONE: SizeLimits = SizeLimits {
        states: usize::MAX,
        transitions: usize::MAX,
        outcomes: usize::MAX,
        humans: usize::MAX,
        import_bytes: usize::MAX,
    };

    /// Every limit `request` exceeds, pointing at the field.
    pub fn check(&self, request: &SessionRequest) -> Vec<FieldError> {
        let mut errors = Vec::new();
        self.check_model(&request.robot, "/robot", &mut errors);
        if request.humans.len() > self.humans {
            errors.push(FieldError::new(
                "/humans",
                format!(
                    "at most {} human models, got {}",
                    self.humans,
                    request.humans.len()
                ),
            ));
        } else {
            for (i, human) in request.humans.iter().enumerate() {
                self.check_model(human, &pointer_join("/humans", i), &mut errors);
            }
        }
        errors
    }

    fn check_model(&self, model: &ModelInput, at: &str, errors: &mut Vec<FieldError>) {
        if let Some(grid) = &model.grid {
            let cells = grid.rows.len() * grid.rows.first().map_or(0, |r| r.chars().count());
            if cells > self.states {
                errors.push(FieldError::new(
                    pointer_join(&pointer_join(at, "grid"), "rows"),
                    format!("at most {} cells, this grid has {cells}", self.states),
                ));
            }
        }
        if let Some(states) = model.states.as_ref().filter(|s| s.len() > self.states) {
            errors.push(FieldError::new(
                pointer_join(at, "states"),
                format!("at most {} states, got {}", self.states, states.len()),
            ));
        }
        let Some(transitions) = &model.transitions else {
            return;
        };
        let transitions_at = pointer_join(at, "transitions");
        if transitions.len() > self.transitions {
            errors.push(FieldError::new(
                transitions_at,
                format!(
                    "at most {} transitions, got {}",
                    self.transitions,
                    transitions.len()
                ),
            ));
            return;
        }
        for (j, t) in transitions.iter().enumerate() {
            if t.outcomes.0.len() > self.outcomes {
                errors.push(FieldError::new(
                    pointer_join(&pointer_join(&transitions_at, j), "outcomes"),
                    format!(
                        "at most {} outcomes, got {}",
                        self.outcomes,
                        t.outcomes.0.len()
                    ),
                ));
            }
        }
    }
}
