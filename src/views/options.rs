//! The session's `options` echo (docs/api.md, Options).

use serde_json::{Map, Value};

use implicit_goals_core::input::OptionsInput;
use implicit_goals_core::validate::options::{Options, Prior};

/// The session's `options` (docs/api.md, Options): the three every session shows, with
/// defaults filled in, and `prior`, `priors`, `cost`, `costs`,
/// `not_sure_rate` only where the request gave them, and `question_price`
/// where it is set.
pub fn options_view(options: &Options, given: Option<&OptionsInput>) -> Value {
    fn by_id(entries: &[(String, u32, f64)]) -> Value {
        Value::Object(
            entries
                .iter()
                .map(|(id, _, value)| (id.clone(), Value::from(*value)))
                .collect(),
        )
    }
    let mut view = Map::new();
    let achievement = serde_json::to_value(options.achievement).expect("a name serializes");
    let strategy = serde_json::to_value(options.strategy).expect("a name serializes");
    view.insert("achievement".into(), achievement);
    view.insert("discount".into(), Value::from(options.discount));
    view.insert("strategy".into(), strategy);
    let gave = |field: fn(&OptionsInput) -> bool| given.is_some_and(field);
    if gave(|o| o.prior.is_some()) {
        let prior = match options.prior {
            Prior::Fixed(p) => Value::from(p),
            Prior::Frequency => Value::from("frequency"),
        };
        view.insert("prior".into(), prior);
    }
    if gave(|o| o.priors.is_some()) {
        view.insert("priors".into(), by_id(&options.priors));
    }
    if gave(|o| o.cost.is_some()) {
        view.insert("cost".into(), Value::from(options.cost));
    }
    if gave(|o| o.costs.is_some()) {
        view.insert("costs".into(), by_id(&options.costs));
    }
    if gave(|o| o.not_sure_rate.is_some()) {
        view.insert("not_sure_rate".into(), Value::from(options.not_sure_rate));
    }
    if let Some(price) = options.question_price {
        view.insert("question_price".into(), Value::from(price));
    }
    Value::Object(view)
}
