//! What an FMU declares, it does and explains:
//! - the drivetrain FMUs declare the `logEvents` category and four event indicators (each side's
//!   controller saturating, each side's bound passing the corner speed): with `logEvents` on, a
//!   Co-Simulation run logs one line in that category for every change of those conditions, at
//!   the communication point where it is seen, naming the flag output that changed;
//! - the displayUnit `g` is standard gravity, not the `gravity` parameter: the description of
//!   every variable shown in g, and of `gravity`, gives the factor the XML declares.
mod common;

use common::{models, Host, Model, OK};
use std::ffi::CString;
use tracked_vehicle::ffi::*;

/// The drive FMUs: those with `torqueLimited*` flags.
fn drives() -> impl Iterator<Item = &'static Model> {
    models().iter().filter(|m| m.has("torqueLimitedLeft"))
}

/// The inputs at time `t`: 10 m/s commanded for 2 s, then 0 (the drive runs up past its corner
/// speed, saturated, and back); a sprocket speed input follows the command with a lag.
fn inputs(m: &Model, t: f64) -> Vec<f64> {
    let speed = if t < 2.0 { 10.0 } else { 0.0 };
    let ramp = 33.0
        * (t / 1.5).min(1.0)
        * if t < 2.0 {
            1.0
        } else {
            (3.5 - t).max(0.0) / 1.5
        };
    m.inputs()
        .iter()
        .map(|v| match v.name.as_str() {
            "speedCommand" => speed,
            "steerRatio" => 1.2,
            n if n.starts_with("sprocketSpeed") => ramp,
            _ => 0.0, // load torques
        })
        .collect()
}

#[test]
fn drives_log_each_change_of_their_conditions_in_log_events() {
    let mut checked = 0;
    for m in drives() {
        let mut h = Host::initialised_of(m);
        let events = CString::new("logEvents").unwrap();
        let categories = [events.as_ptr()];
        // SAFETY: a live instance, one NUL-terminated category name.
        assert_eq!(
            unsafe { fmi2SetDebugLogging(h.c, 1, 1, categories.as_ptr()) },
            OK
        );
        let names = ["torqueLimitedLeft", "torqueLimitedRight"];
        let mut before = names.map(|n| h.get_bool(n));
        let (mut changes, mut corner) = (0, 0);
        for k in 0..400 {
            h.set_inputs(&inputs(m, k as f64 * 0.01));
            assert_eq!(h.step(0.01), OK, "{}: {:?}", m.id, h.take());
            let lines: Vec<String> = h
                .take()
                .into_iter()
                .filter(|r| r.category == "logEvents")
                .map(|r| r.message)
                .collect();
            let now = names.map(|n| h.get_bool(n));
            for (i, name) in names.iter().enumerate() {
                let logged = lines.iter().filter(|l| l.contains(name)).count();
                let changed = usize::from(now[i] != before[i]);
                assert_eq!(
                    logged, changed,
                    "{} step {k}: {name} {} -> {}, logged {lines:?}",
                    m.id, before[i], now[i]
                );
                changes += changed;
            }
            corner += lines.iter().filter(|l| l.contains("corner speed")).count();
            before = now;
        }
        assert!(changes >= 4, "{}: {changes} flag changes", m.id);
        assert!(corner >= 2, "{}: {corner} corner-speed lines", m.id);
        checked += 1;
    }
    assert_eq!(checked, 2, "Drivetrain and DrivetrainTorque");
}

/// The value of attribute `name` in the XML tag that starts at `tag`.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let end = tag.find('>')?;
    let at = tag[..end].find(&format!(" {name}=\""))? + name.len() + 3;
    Some(&tag[at..at + tag[at..].find('"')?])
}

#[test]
fn descriptions_say_which_gravity_the_display_unit_g_is() {
    let mut checked = 0;
    for m in models() {
        let Some(at) = m.xml.find("<DisplayUnit name=\"g\"") else {
            continue;
        };
        let factor: f64 = attribute(&m.xml[at..], "factor").unwrap().parse().unwrap();
        let g = 1.0 / factor;
        for tag in m.xml.split("<ScalarVariable").skip(1) {
            let name = attribute(tag, "name").unwrap();
            let in_g = tag[..tag.find("</ScalarVariable>").unwrap()].contains("displayUnit=\"g\"");
            if !(in_g || name == "gravity") {
                continue;
            }
            let description = attribute(tag, "description").unwrap_or("");
            let stated = description
                .split([' ', ','])
                .filter_map(|w| w.parse::<f64>().ok())
                .any(|x| (x - g).abs() < 1e-12 * g);
            assert!(
                stated && description.contains("standard gravity"),
                "{}.{name}: {description:?} does not say the g it is shown in is {g}",
                m.id
            );
            checked += 1;
        }
    }
    assert!(
        checked >= 6,
        "latac, longac and gravity of both vehicles: {checked}"
    );
}
