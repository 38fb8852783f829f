//! URDF (docs/model.md §22): the platform as the root link, continuous joints, sphere wheels.

use std::fmt::Write;

use super::tree::{Body, Shape, Tree};
use super::xml::{comment, escape, numbers};

/// Velocity limit written for a joint the vehicle file gives no rate limit (URDF requires one).
const UNLIMITED_RATE: f64 = 1e6;

/// The URDF text of `tree`, `header` as its first comment.
pub fn write(tree: &Tree, header: &[String]) -> String {
    let mut out = String::from("<?xml version=\"1.0\"?>\n");
    out.push_str(&comment(header, ""));
    let _ = writeln!(out, "<robot name=\"{}\">", escape(&tree.name));
    for (k, b) in tree.bodies.iter().enumerate() {
        link(b, &mut out);
        if let Some(parent) = b.parent {
            joint(b, &tree.bodies[parent], &mut out);
        }
        if let Shape::Sphere { friction, .. } = b.shape {
            let mu = numbers(&[friction]);
            let _ = writeln!(
                out,
                "  <gazebo reference=\"{}\">\n    <mu1>{mu}</mu1>\n    <mu2>{mu}</mu2>\n  </gazebo>",
                escape(&tree.bodies[k].name)
            );
        }
    }
    out.push_str("</robot>\n");
    out
}

/// A `<link>` with its inertial and geometry.
fn link(b: &Body, out: &mut String) {
    let i = &b.inertia;
    let _ = writeln!(out, "  <link name=\"{}\">", escape(&b.name));
    let _ = writeln!(
        out,
        "    <inertial>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <mass value=\"{}\"/>\n      \
         <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>\n    </inertial>",
        numbers(&b.centre),
        numbers(&[b.mass]),
        numbers(&[i[0][0]]),
        numbers(&[i[0][1]]),
        numbers(&[i[0][2]]),
        numbers(&[i[1][1]]),
        numbers(&[i[1][2]]),
        numbers(&[i[2][2]]),
    );
    match &b.shape {
        Shape::Plate { centre, half } => {
            let size: Vec<f64> = half.iter().map(|h| 2.0 * h).collect();
            let _ = writeln!(
                out,
                "    <visual>\n      <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n      <geometry><box size=\"{}\"/></geometry>\n    </visual>",
                numbers(centre),
                numbers(&size)
            );
        }
        Shape::Rod { .. } => {}
        Shape::Sphere { radius, .. } => {
            let sphere = format!(
                "<geometry><sphere radius=\"{}\"/></geometry>",
                numbers(&[*radius])
            );
            let _ = writeln!(
                out,
                "    <visual>\n      {sphere}\n    </visual>\n    <collision>\n      {sphere}\n    </collision>"
            );
        }
    }
    out.push_str("  </link>\n");
}

/// The continuous `<joint>` from `parent` to `b`, with its limits and damping.
fn joint(b: &Body, parent: &Body, out: &mut String) {
    let Some(h) = &b.hinge else { return };
    let _ = writeln!(
        out,
        "  <joint name=\"{}\" type=\"continuous\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    \
         <origin xyz=\"{}\" rpy=\"0 0 0\"/>\n    <axis xyz=\"{}\"/>",
        escape(&h.name),
        escape(&parent.name),
        escape(&b.name),
        numbers(&b.origin),
        numbers(&h.axis)
    );
    if let Some(effort) = h.torque_limit {
        let _ = writeln!(
            out,
            "    <limit effort=\"{}\" velocity=\"{}\"/>",
            numbers(&[effort]),
            numbers(&[h.rate_limit.unwrap_or(UNLIMITED_RATE)])
        );
    }
    let _ = writeln!(out, "    <dynamics damping=\"{}\"/>", numbers(&[h.damping]));
    out.push_str("  </joint>\n");
}
