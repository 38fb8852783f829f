//! What a figure is made of: panels of curves over time.

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Its legend entry.
    pub label: String,
    /// (t, value) points.
    pub points: Vec<(f64, f64)>,
}

/// One panel: a title, axis labels with units, curves, linear or log scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// The title.
    pub title: String,
    /// The y-axis label with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Log scale (values <= 0 are left out).
    pub log: bool,
    /// A horizontal reference line (value, label).
    pub reference: Option<(f64, String)>,
    /// The x axis's range: time in s for the run's figures, arc length for a plan's.
    pub t_range: (f64, f64),
    /// The x axis's label with its unit.
    pub x_label: &'static str,
    /// Values the y axis shows whatever the curves (so that panels side by side can share a scale).
    pub y_include: Option<(f64, f64)>,
    /// Curves drawn widest first and narrower after, so that coinciding ones stay visible.
    pub layered: bool,
}
