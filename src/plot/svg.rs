//! Named groups in plotters' SVG output.
//!
//! plotters writes one flat list of elements. To let readers and tests find
//! what an element shows, [`Groups::open`] and [`Groups::close`] draw a tiny
//! marker text where a group starts or ends, and [`Groups::finish`] replaces
//! each marker element with `<g class=".." data-..="..">` or `</g>`. The
//! marker starts with a private-use character, so no label can look like one.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{draw_err, PlotError};

const MARK: char = '\u{E000}';

/// The groups of one SVG document, in the order they were opened.
#[derive(Debug, Default)]
pub(crate) struct Groups {
    tags: Vec<String>,
}

fn escape(value: &str) -> String {
    let mut s = String::with_capacity(value.len());
    for c in value.chars() {
        match c {
            '<' => s.push_str("&lt;"),
            '>' => s.push_str("&gt;"),
            '&' => s.push_str("&amp;"),
            '"' => s.push_str("&quot;"),
            '\'' => s.push_str("&apos;"),
            c => s.push(c),
        }
    }
    s
}

impl Groups {
    fn mark<DB: DrawingBackend>(
        &mut self,
        area: &DrawingArea<DB, Shift>,
        tag: String,
    ) -> Result<(), PlotError> {
        let id = self.tags.len();
        self.tags.push(tag);
        area.draw(&Text::new(
            format!("{MARK}{id}"),
            (0, 0),
            ("sans-serif", 1).into_font(),
        ))
        .map_err(draw_err("group marker"))
    }

    /// Starts `<g class="{class}" data-{k}="{v}"..>` at this point of the drawing.
    pub(crate) fn open<DB: DrawingBackend>(
        &mut self,
        area: &DrawingArea<DB, Shift>,
        class: &str,
        data: &[(&str, String)],
    ) -> Result<(), PlotError> {
        let mut tag = format!("<g class=\"{}\"", escape(class));
        for (k, v) in data {
            tag.push_str(&format!(" data-{k}=\"{}\"", escape(v)));
        }
        tag.push('>');
        self.mark(area, tag)
    }

    /// Ends the innermost open group.
    pub(crate) fn close<DB: DrawingBackend>(
        &mut self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        self.mark(area, "</g>".to_string())
    }

    /// Replaces the markers in `svg` (plotters' finished output) by the group tags.
    pub(crate) fn finish(self, svg: &str) -> String {
        let mut out = String::with_capacity(svg.len() + self.tags.len() * 40);
        let mut rest = svg;
        while let Some(m) = rest.find(MARK) {
            let (Some(open), Some(close_rel)) = (rest[..m].rfind("<text"), rest[m..].find("</text>")) else {
                break;
            };
            let digits: String = rest[m + MARK.len_utf8()..]
                .chars()
                .take_while(|c| c.is_ascii_digit())
                .collect();
            let Some(tag) = digits.parse::<usize>().ok().and_then(|id| self.tags.get(id)) else {
                break;
            };
            out.push_str(&rest[..open]);
            out.push_str(tag);
            let mut end = m + close_rel + "</text>".len();
            if rest[end..].starts_with('\n') {
                end += 1;
            }
            out.push('\n');
            rest = &rest[end..];
        }
        out.push_str(rest);
        out
    }
}

/// Renders `draw` onto an SVG canvas of `size` pixels with a white
/// background, then turns the group markers into groups.
pub(crate) fn render<F>(size: (u32, u32), draw: F) -> Result<String, PlotError>
where
    F: FnOnce(&DrawingArea<SVGBackend<'_>, Shift>, &mut Groups) -> Result<(), PlotError>,
{
    let mut text = String::new();
    let mut groups = Groups::default();
    {
        let root = SVGBackend::with_string(&mut text, size).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err("background"))?;
        draw(&root, &mut groups)?;
        root.present().map_err(draw_err("figure"))?;
    }
    Ok(groups.finish(&text))
}
