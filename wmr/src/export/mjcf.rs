//! MuJoCo's MJCF (docs/model.md §22): the tree under a free joint, a ground plane, motors.

use std::fmt::Write;

use super::tree::{Body, Hinge, Shape, Tree};
use super::xml::{comment, escape, numbers};

/// The wheel contacts' time constant and damping ratio: stiffer than MuJoCo's default
/// (0.02 s), so that the soft contact creeps little where the rolling model does not slip
/// (at least two 1 ms steps, as MuJoCo requires for a stable contact).
const SOLREF: &str = "0.004 1";

/// The wheel contacts' impedance: close to 1 at once, a hard contact.
const SOLIMP: &str = "0.99 0.999 0.001";

/// The MJCF text of `tree`, `header` as its first comment.
pub fn write(tree: &Tree, header: &[String]) -> String {
    let mut out = comment(header, "");
    let _ = writeln!(out, "<mujoco model=\"{}\">", escape(&tree.name));
    out.push_str("  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>\n");
    out.push_str(
        "  <option timestep=\"0.001\" gravity=\"0 0 -9.81\" cone=\"elliptic\" impratio=\"10\" \
         integrator=\"implicitfast\"/>\n",
    );
    out.push_str("  <worldbody>\n");
    out.push_str(
        "    <geom name=\"ground\" type=\"plane\" size=\"0 0 1\" rgba=\"0.85 0.85 0.8 1\"/>\n",
    );
    body(tree, 0, 2, &mut out);
    out.push_str("  </worldbody>\n  <actuator>\n");
    // Motors in canonical joint order (drive, steer, unit by unit): ctrl is x of docs/model.md §6.
    for (k, link) in tree.bodies.iter().enumerate() {
        if link.parent != Some(0) {
            continue;
        }
        let wheels = tree.bodies.iter().filter(|b| b.parent == Some(k));
        for hinge in wheels.chain([link]).filter_map(|b| b.hinge.as_ref()) {
            motor(hinge, &mut out);
        }
    }
    out.push_str("  </actuator>\n</mujoco>\n");
    out
}

/// The `<motor>` of `hinge`, named as its joint, limited to its torque limit.
fn motor(hinge: &Hinge, out: &mut String) {
    let name = escape(&hinge.name);
    let _ = match hinge.torque_limit {
        Some(l) => writeln!(
            out,
            "    <motor name=\"{name}\" joint=\"{name}\" ctrlrange=\"{}\"/>",
            numbers(&[-l, l])
        ),
        None => writeln!(out, "    <motor name=\"{name}\" joint=\"{name}\"/>"),
    };
}

/// Body `index` and its children, indented by `depth` levels.
fn body(tree: &Tree, index: usize, depth: usize, out: &mut String) {
    let b = &tree.bodies[index];
    let pad = "  ".repeat(depth);
    let _ = writeln!(
        out,
        "{pad}<body name=\"{}\" pos=\"{}\">",
        escape(&b.name),
        numbers(&b.origin)
    );
    match &b.hinge {
        None => {
            let _ = writeln!(out, "{pad}  <freejoint name=\"{}\"/>", escape(&b.name));
        }
        Some(h) => {
            let _ = writeln!(
                out,
                "{pad}  <joint name=\"{}\" type=\"hinge\" axis=\"{}\" damping=\"{}\"/>",
                escape(&h.name),
                numbers(&h.axis),
                numbers(&[h.damping])
            );
        }
    }
    inertial(b, &pad, out);
    geom(b, &pad, out);
    for (k, child) in tree.bodies.iter().enumerate() {
        if child.parent == Some(index) {
            body(tree, k, depth + 1, out);
        }
    }
    let _ = writeln!(out, "{pad}</body>");
}

/// The body's `<inertial>`: mass centre, mass and the full inertia about the mass centre.
fn inertial(b: &Body, pad: &str, out: &mut String) {
    let i = &b.inertia;
    let _ = writeln!(
        out,
        "{pad}  <inertial pos=\"{}\" mass=\"{}\" fullinertia=\"{}\"/>",
        numbers(&b.centre),
        numbers(&[b.mass]),
        numbers(&[i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]])
    );
}

/// The body's geometry: visual only for the platform and links, the contact sphere of a wheel.
fn geom(b: &Body, pad: &str, out: &mut String) {
    let name = escape(&b.name);
    let visual = "contype=\"0\" conaffinity=\"0\" group=\"1\"";
    let _ = match &b.shape {
        Shape::Plate { centre, half } => writeln!(
            out,
            "{pad}  <geom name=\"{name}\" type=\"box\" pos=\"{}\" size=\"{}\" {visual} rgba=\"0.3 0.45 0.7 1\"/>",
            numbers(centre),
            numbers(half)
        ),
        Shape::Rod { from, to } => writeln!(
            out,
            "{pad}  <geom name=\"{name}\" type=\"capsule\" fromto=\"{} {}\" size=\"0.008\" {visual} rgba=\"0.4 0.4 0.4 1\"/>",
            numbers(from),
            numbers(to)
        ),
        Shape::Sphere { radius, friction } => writeln!(
            out,
            "{pad}  <geom name=\"{name}\" type=\"sphere\" size=\"{}\" condim=\"3\" priority=\"1\" friction=\"{} 0 0\" solref=\"{SOLREF}\" solimp=\"{SOLIMP}\" rgba=\"0.15 0.15 0.15 1\"/>",
            numbers(&[*radius]),
            numbers(&[*friction])
        ),
    };
}
