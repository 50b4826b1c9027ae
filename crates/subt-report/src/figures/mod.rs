//! The figures of one run. Each file is one figure, drawn by the same code on a PNG and an
//! SVG backend ([`write_figure`]).

mod distances;
mod heading_rate;
mod output;
mod solver_time;
pub mod style;
mod top_view;

pub use distances::DistancesFigure;
pub use heading_rate::{unwrap_angle, HeadingRateFigure};
pub use output::{write_figure, Figure};
pub use solver_time::SolverTimeFigure;
pub use top_view::TopViewFigure;
