//! A scenario's stats recounted from its sessions as the export gives
//! them, with formulas of its own (two passes over the values, Student's
//! t from `statrs`): what the kept stats are checked against.

use std::collections::BTreeMap;

use serde_json::{json, Value};
use statrs::distribution::{ContinuousCDF, StudentsT};

/// Where `kept` and `recounted` differ (numbers by more than 1e-9
/// relative), one line each, from `path`.
pub fn differences(kept: &Value, recounted: &Value, path: &str, out: &mut Vec<String>) {
    let (a, b) = (kept, recounted);
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            let (x, y) = (x.as_f64().unwrap(), y.as_f64().unwrap());
            if (x - y).abs() > 1e-9 * x.abs().max(y.abs()).max(1.0) {
                out.push(format!("{path}: kept {x}, recounted {y}"));
            }
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
            for (i, (x, y)) in x.iter().zip(y).enumerate() {
                differences(x, y, &format!("{path}/{i}"), out);
            }
        }
        (Value::Object(x), Value::Object(y)) if x.len() == y.len() => {
            for (key, x) in x {
                match y.get(key) {
                    Some(y) => differences(x, y, &format!("{path}/{key}"), out),
                    None => out.push(format!("{path}/{key}: not recounted")),
                }
            }
        }
        _ if a == b => {}
        _ => out.push(format!("{path}: kept {a}, recounted {b}")),
    }
}

/// A sample's mean and its standard deviation dividing by n − 1.
fn mean_sd(values: &[f64]) -> (Option<f64>, Option<f64>) {
    let n = values.len() as f64;
    let mean = (!values.is_empty()).then(|| values.iter().sum::<f64>() / n);
    let sd = mean
        .filter(|_| values.len() >= 2)
        .map(|m| (values.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt());
    (mean, sd)
}

fn t_975(df: f64) -> f64 {
    StudentsT::new(0.0, 1.0, df).unwrap().inverse_cdf(0.975)
}

fn figures(values: &[f64]) -> Value {
    let (mean, sd) = mean_sd(values);
    let n = values.len() as f64;
    let ci95 = mean.zip(sd).map(|(m, s)| {
        let half = t_975(n - 1.0) * s / n.sqrt();
        [m - half, m + half]
    });
    json!({"mean": mean, "sd": sd, "ci95": ci95})
}

/// Welch's interval of `b`'s mean minus `a`'s: the difference, the
/// interval and the degrees of freedom (none while neither varies).
fn welch(a: &[f64], b: &[f64]) -> Value {
    let ((Some(ma), Some(sa)), (Some(mb), Some(sb))) = (mean_sd(a), mean_sd(b)) else {
        let difference = mean_sd(a).0.zip(mean_sd(b).0).map(|(a, b)| b - a);
        return json!({"difference": difference, "ci95": null, "df": null});
    };
    let (va, vb) = (sa * sa / a.len() as f64, sb * sb / b.len() as f64);
    let d = mb - ma;
    if va + vb == 0.0 {
        return json!({"difference": d, "ci95": [d, d], "df": null});
    }
    let df =
        (va + vb).powi(2) / (va * va / (a.len() as f64 - 1.0) + vb * vb / (b.len() as f64 - 1.0));
    let half = t_975(df) * (va + vb).sqrt();
    json!({"difference": d, "ci95": [d - half, d + half], "df": df})
}

fn median(mut values: Vec<f64>) -> Option<f64> {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some((values[n / 2 - 1] + values[n / 2]) / 2.0),
    }
}

/// The stats a scenario body should hold, counted from every one of its
/// sessions `rows` (the export's, `?status=all`), in conditions `names`,
/// over candidates `ids`.
pub fn stats(rows: &[Value], names: &[String], ids: &[String]) -> Value {
    let finished: Vec<&Value> = rows.iter().filter(|r| r["status"] == "finished").collect();
    // The current answers: a changed or withdrawn one stays in the data
    // with `replaced_at`.
    let current = |r: &Value| -> Vec<Value> {
        (r["answers"].as_array().unwrap().iter())
            .filter(|a| a["replaced_at"].is_null())
            .cloned()
            .collect()
    };
    let questions = |of: &[&Value]| -> Vec<f64> {
        of.iter()
            .map(|r| current(r).iter().filter(|a| a["asked"] == true).count() as f64)
            .collect()
    };
    let outcomes = |of: &[&Value]| {
        let kind = |k: &str| of.iter().filter(|r| r["outcome_kind"] == k).count();
        json!({"achievable": kind("achievable"), "infeasible": kind("infeasible")})
    };
    let all = questions(&finished);
    let n = all.len() as f64;
    let mean = (!all.is_empty()).then(|| all.iter().sum::<f64>() / n);
    let sd = mean.map(|m| (all.iter().map(|q| (q - m).powi(2)).sum::<f64>() / n).sqrt());
    let mut counts: BTreeMap<String, i64> = BTreeMap::new();
    for q in &all {
        *counts.entry(q.to_string()).or_default() += 1;
    }
    let candidates: Vec<Value> = (ids.iter())
        .map(|id| {
            let answers: Vec<Value> = (finished.iter())
                .flat_map(|r| current(r))
                .filter(|a| a["state"] == id.as_str())
                .collect();
            let count = |f: &dyn Fn(&Value) -> bool| answers.iter().filter(|a| f(a)).count();
            json!({
                "state": id,
                "asked": count(&|a| a["asked"] == true),
                "confirmed": count(&|a| a["is_subgoal"] == true),
                "denied": count(&|a| a["is_subgoal"] == false),
            })
        })
        .collect();
    let of = |name: &str| -> Vec<&Value> {
        (finished.iter().copied())
            .filter(|r| r["condition"] == name)
            .collect()
    };
    let conditions: Vec<Value> = (names.iter())
        .map(|name| {
            let these = of(name);
            let times: Vec<f64> = (these.iter())
                .flat_map(|r| current(r))
                .filter(|a| a["asked"] == true)
                .filter_map(|a| a["response_ms"].as_f64())
                .collect();
            let count = |status: &str| {
                (rows.iter())
                    .filter(|r| r["condition"] == name.as_str() && r["status"] == status)
                    .count()
            };
            json!({
                "name": name,
                "sessions": rows.iter().filter(|r| r["condition"] == name.as_str()).count(),
                "finished": these.len(),
                "abandoned": count("abandoned"),
                "questions": figures(&questions(&these)),
                "response_ms": {"median": median(times)},
                "outcomes": outcomes(&these),
            })
        })
        .collect();
    let baseline = questions(&of(&names[0]));
    let comparison: Vec<Value> = (names.iter().skip(1))
        .map(|name| {
            let mut entry = welch(&baseline, &questions(&of(name)));
            entry["condition"] = json!(name);
            entry["against"] = json!(names[0]);
            entry
        })
        .collect();
    json!({
        "sessions": rows.len(),
        "finished": finished.len(),
        "questions": {"mean": mean, "sd": sd, "counts": counts},
        "candidates": candidates,
        "outcomes": outcomes(&finished),
        "conditions": conditions,
        "comparison": comparison,
    })
}
