//! What a sweep directory stores: the results table and `manifest.json` ([`results`]),
//! `links.csv` ([`links`]), and their Parquet copies ([`parquet`]).

pub mod links;
pub mod parquet;
pub mod results;
