//! How fast one join key may join (a scenario's `joins_per_minute`): one
//! rate limiter per scenario in each process, a GCRA from `governor`, so a
//! link posted where it should not be cannot fill a study in a moment.
//! Each process counts its own joins: with several, the limit holds per
//! process.

use std::collections::HashMap;
use std::num::NonZeroU32;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use governor::clock::{Clock, DefaultClock};
use governor::{DefaultDirectRateLimiter, Quota, RateLimiter};

/// Scenarios whose limiters are kept at once; past it they start afresh
/// (a fresh limiter is at its full burst, so this errs towards letting in).
const KEPT: usize = 10_000;

/// The limiters of the scenarios joined lately.
#[derive(Default)]
pub struct JoinLimits {
    limiters: Mutex<HashMap<String, (u32, Arc<DefaultDirectRateLimiter>)>>,
}

impl JoinLimits {
    /// Takes one join of `scenario`, which allows `per_minute`: `Err` with
    /// how long until the next would be taken when it is over the rate.
    pub fn take(&self, scenario: &str, per_minute: u32) -> Result<(), Duration> {
        let limiter = {
            let mut limiters = self.limiters.lock().expect("join limiters");
            if limiters.len() >= KEPT && !limiters.contains_key(scenario) {
                limiters.clear();
            }
            let entry = limiters
                .entry(scenario.to_owned())
                .or_insert_with(|| (per_minute, limiter(per_minute)));
            if entry.0 != per_minute {
                *entry = (per_minute, limiter(per_minute));
            }
            entry.1.clone()
        };
        limiter
            .check()
            .map_err(|not_until| not_until.wait_time_from(DefaultClock::default().now()))
    }
}

fn limiter(per_minute: u32) -> Arc<DefaultDirectRateLimiter> {
    let rate = NonZeroU32::new(per_minute).unwrap_or(NonZeroU32::MIN);
    Arc::new(RateLimiter::direct(Quota::per_minute(rate)))
}

#[cfg(test)]
mod tests {
    use super::JoinLimits;

    #[test]
    fn a_scenario_takes_its_rate_and_no_more() {
        let limits = JoinLimits::default();
        for _ in 0..3 {
            assert!(limits.take("s", 3).is_ok());
        }
        let wait = limits.take("s", 3).unwrap_err();
        assert!(
            wait.as_secs_f64() > 0.0 && wait.as_secs_f64() <= 20.0,
            "{wait:?}"
        );
        assert!(
            limits.take("other", 3).is_ok(),
            "scenarios are counted apart"
        );
    }
}
