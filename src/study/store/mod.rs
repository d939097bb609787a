//! A report on disk: what its files are called ([`names`]) and which columns
//! its tables hold ([`columns`]), the report directory as a target the tool
//! may write ([`output`]: claim, stage, swap), its tables read back
//! ([`frames`]), a written report read back and verified ([`stored`]), and two
//! reports compared ([`diff`]). The report writer (`report`) and the run
//! orchestrator (`run`) use it; it imports nothing of what a report says.

pub mod columns;
pub mod diff;
pub mod frames;
pub mod names;
pub mod output;
pub mod stored;
