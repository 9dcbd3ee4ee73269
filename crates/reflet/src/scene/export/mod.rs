//! Scene descriptions written in other renderers' formats.

pub mod mitsuba;
