//! What a caller describes: series, line charts, plane figures.

/// One line of a chart: a time series of a [`LineChart`] or a trajectory of a
/// [`PlaneFigure`].
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Series {
    /// Legend text; an empty label gives no legend entry.
    pub label: String,
    /// Points `(x, y)` in drawing order; non-finite points are skipped and
    /// split the line.
    pub points: Vec<(f64, f64)>,
    /// Palette index (`style::PALETTE`); `None` uses the series' position.
    pub color: Option<usize>,
    /// Draw the line dashed.
    pub dashed: bool,
}

impl Series {
    /// Solid series with the default colour.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            color: None,
            dashed: false,
        }
    }

    /// Sets the palette index.
    pub(crate) fn with_color(mut self, index: usize) -> Self {
        self.color = Some(index);
        self
    }

    /// Makes the line dashed.
    pub(crate) fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// A chart of one or more series over a common x axis.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct LineChart {
    /// Title drawn above the chart.
    pub title: String,
    /// X axis description including the unit, e.g. `"t [s]"`.
    pub x_label: String,
    /// Y axis description including the unit, e.g. `"|u| [N]"`.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Logarithmic y axis; values `<= 0` are drawn at a floor one decade below
    /// the smallest positive value (`1e-12` if there is none), and the figure
    /// says so.
    pub log_y: bool,
    /// Horizontal dashed lines with a label, e.g. `(max_force, "max force")`.
    /// With `log_y`, lines at values `<= 0` are omitted.
    pub hlines: Vec<(f64, String)>,
    /// Free text drawn under the chart, e.g. `"showing 12 of 200 agents"`.
    pub note: Option<String>,
}

/// How a [`Circle`] is drawn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) enum CircleStyle {
    /// Translucent fill plus solid outline (obstacles).
    #[default]
    Filled,
    /// Solid outline only.
    Outline,
    /// Dashed outline (safety margins, sensing radii).
    Dashed,
}

/// A circle in plane coordinates (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Circle {
    /// Centre `(x, y)`.
    pub center: (f64, f64),
    /// Radius; non-positive or non-finite circles are skipped.
    pub radius: f64,
    /// Fill/outline style.
    pub style: CircleStyle,
    /// Palette index; `None` draws neutral grey.
    pub color: Option<usize>,
    /// Text drawn just above the circle.
    pub label: Option<String>,
}

/// A polygon or polyline in plane coordinates (metres).
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Polygon {
    /// Vertices in order.
    pub points: Vec<(f64, f64)>,
    /// Closed polygons are filled translucently and outlined; open ones are
    /// drawn as a polyline (walls).
    pub closed: bool,
    /// Palette index; `None` draws neutral grey.
    pub color: Option<usize>,
    /// Drawn as a dashed outline without fill (rings around an obstacle).
    pub dashed: bool,
    /// Text drawn just above the topmost vertex.
    pub label: Option<String>,
}

/// Kind of a [`Marker`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub(crate) enum MarkerKind {
    /// Hollow circle.
    #[default]
    Start,
    /// Filled square.
    End,
    /// Faint filled circle (e.g. an intermediate or reference position).
    Ghost,
    /// Small filled dot with a white rim: where a trajectory is at a time mark.
    Mark,
    /// A cross: where an agent failed.
    Failed,
}

/// A point marker of fixed pixel size.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Marker {
    /// Position `(x, y)`.
    pub at: (f64, f64),
    /// Marker shape.
    pub kind: MarkerKind,
    /// Palette index; `None` draws black.
    pub color: Option<usize>,
    /// Text drawn beside the marker (e.g. the time of a desired point).
    pub label: Option<String>,
}

/// Trajectories and obstacles in the x-y plane, drawn with equal aspect ratio
/// and axes `x [m]` / `y [m]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct PlaneFigure {
    /// Title drawn above the figure.
    pub title: String,
    /// Trajectories, points are `(x, y)`; labels name the agents in the legend.
    pub series: Vec<Series>,
    /// Circular obstacles, margins, goal regions.
    pub circles: Vec<Circle>,
    /// Obstacles in their true shape.
    pub polygons: Vec<Polygon>,
    /// Start/end/ghost markers.
    pub markers: Vec<Marker>,
    /// Legend entries for what is not a series (rings drawn as circles and
    /// polygons), listed after the series.
    pub keys: Vec<Key>,
    /// The part of the plane to show, `(x0, x1, y0, y1)`, widened to equal
    /// scale; `None` shows everything. What lies outside is not drawn.
    pub view: Option<(f64, f64, f64, f64)>,
    /// Free text drawn under the figure.
    pub note: Option<String>,
}

/// A legend entry drawn as a line sample.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Key {
    /// Legend text.
    pub label: String,
    /// Palette index; `None` draws neutral grey.
    pub color: Option<usize>,
    /// Dashed sample.
    pub dashed: bool,
}
