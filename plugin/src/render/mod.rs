//! Pictures a person can look at: an orthographic view of an aggregate coloured by depth
//! (an RGB pixel buffer; the caller encodes it), log-log plots as SVG text, and line and
//! scatter plots as RGB images.

mod depth_view;
mod line_plot;
mod svg_plot;

pub use depth_view::{depth_view, Image};
pub use line_plot::{line_plot, Line, Scale};
pub use svg_plot::{log_log_plot_svg, Series};
