pub mod cli;
pub mod data;
pub mod model;
pub mod report;
pub mod units;
pub mod validate;
