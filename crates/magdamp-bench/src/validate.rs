//! validate (todo)
