//! Torques in the run's own unit: N m, mN m or uN m, by the size of what is drawn.

use super::panel::Panel;

/// The unit a torque axis whose largest |value| is `peak` N m is drawn in, and its factor.
pub(crate) fn torque_scale(peak: f64) -> (&'static str, f64) {
    if peak > 0.0 && peak < 1e-4 {
        ("uN m", 1e6)
    } else if peak > 0.0 && peak < 0.1 {
        ("mN m", 1e3)
    } else {
        ("N m", 1.0)
    }
}

/// A torque in N m as text in its own unit, three significant figures: `4.56 mN m`.
pub fn torque_text(v: f64) -> String {
    let (unit, k) = torque_scale(v.abs());
    let x = v * k;
    let d = if x.abs() >= 100.0 {
        0
    } else if x.abs() >= 10.0 {
        1
    } else {
        2
    };
    format!("{x:.d$} {unit}")
}

/// A panel whose y axis is in N m (its label ends in `(N m)`) in the run's own unit: mN m
/// or uN m where every |value| is small; other panels as they are.
pub fn in_torque_unit(mut panel: Panel) -> Panel {
    let Some(stem) = panel.y_label.strip_suffix("(N m)") else {
        return panel;
    };
    let peak = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1.abs()))
        .chain(panel.reference.iter().map(|r| r.0.abs()))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let (unit, k) = torque_scale(peak);
    if k != 1.0 {
        panel.y_label = format!("{stem}({unit})");
        for s in &mut panel.series {
            for p in &mut s.points {
                p.1 *= k;
            }
        }
        if let Some(r) = &mut panel.reference {
            r.0 *= k;
        }
    }
    panel
}
