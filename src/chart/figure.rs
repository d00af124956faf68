//! Figures: what a chart kind computes, drawn the same way for every kind.
//!
//! A chart kind builds a [`Figure`] of [`Panel`]s, each with curves ([`Series`]), straight
//! reference lines ([`Line`]), shaded bands ([`Band`]) and candidate marks, in display units.
//! This file holds only that data model, apart from the drawing (`draw.rs`), so a kind file reads
//! the types it fills in without the plotters code that draws them.

use crate::sweep::Candidate;
use std::ops::Range;

/// A curve in display units.
#[derive(Clone, Debug)]
pub(crate) struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Palette index.
    pub style: usize,
}

/// What a straight line means (sets its colour and dash pattern).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum LineKind {
    /// A requirement: dashed, dark red.
    Requirement,
    /// A chosen candidate: dash-dot, black.
    Candidate,
    /// A criterion angle or other reference: dotted, grey.
    Reference,
}

/// A straight line across a panel.
#[derive(Clone, Debug)]
pub(crate) struct Line {
    /// x for a vertical line, y for a horizontal one.
    pub at: f64,
    pub vertical: bool,
    pub kind: LineKind,
    /// Lines with the same label in several panels get one label, placed on any of them.
    pub label: Option<String>,
}

/// A shaded band.
#[derive(Clone, Debug)]
pub(crate) struct Band {
    pub from: f64,
    pub to: f64,
    pub vertical: bool,
    pub label: Option<String>,
}

/// A chart panel.
#[derive(Clone, Debug)]
pub(crate) struct Panel {
    pub x_desc: String,
    pub y_desc: Option<String>,
    pub x: Range<f64>,
    pub y: Range<f64>,
    /// The x axis grows to the left (data x are drawn at −x).
    pub x_reversed: bool,
    pub series: Vec<Series>,
    pub lines: Vec<Line>,
    pub bands: Vec<Band>,
    /// Candidate points (drawn as large rings).
    pub marks: Vec<(f64, f64)>,
    pub legend_title: String,
    /// A small caption above the panel (grid layouts).
    pub caption: Option<String>,
    /// The one candidate the panel is drawn for, when it is (the candidate chart's panels).
    pub subject: Option<Candidate>,
}

impl Panel {
    pub fn new(x_desc: &str, y_desc: &str, x: Range<f64>, y: Range<f64>) -> Panel {
        Panel {
            x_desc: x_desc.into(),
            y_desc: Some(y_desc.into()),
            x,
            y,
            x_reversed: false,
            series: Vec::new(),
            lines: Vec::new(),
            bands: Vec::new(),
            marks: Vec::new(),
            legend_title: String::new(),
            caption: None,
            subject: None,
        }
    }

    pub fn line(&mut self, at: f64, vertical: bool, kind: LineKind, label: Option<String>) {
        self.lines.push(Line {
            at,
            vertical,
            kind,
            label,
        });
    }
}

/// How the panels are laid out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Layout {
    /// Two panels sharing the vertical axis; the left one carries it.
    Quadrants,
    /// Panels side by side, each with its own axes and legend.
    Row,
    /// A grid of small panels with `cols` columns and one legend for all.
    Grid(usize),
}

/// A whole chart.
#[derive(Clone, Debug)]
pub(crate) struct Figure {
    pub title: String,
    pub subtitle: Vec<String>,
    pub layout: Layout,
    pub panels: Vec<Panel>,
}
