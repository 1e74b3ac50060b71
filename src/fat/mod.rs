//! Face Animation Tables.
