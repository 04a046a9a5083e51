//! `contacts.csv`: every contact a backend recorded ([`crate::backend::Contact`]).

use std::io::Write;
use std::path::Path;

use super::atomic::AtomicFile;
use crate::backend::Contact;
use crate::error::{Error, Result};

/// Writes `contacts.csv`: `t_start,t_end,a,b,max_depth` (`t_end` empty while still touching).
pub fn write_csv(path: &Path, contacts: &[Contact]) -> Result<()> {
    let mut f = AtomicFile::create(path)?;
    let w = f.writer();
    let io = |source| Error::Write {
        path: path.to_path_buf(),
        source,
    };
    writeln!(w, "t_start,t_end,a,b,max_depth").map_err(io)?;
    for c in contacts {
        let end = c.t_end.map(|t| t.to_string()).unwrap_or_default();
        writeln!(w, "{},{end},{},{},{}", c.t_start, c.a, c.b, c.max_depth).map_err(io)?;
    }
    f.commit()
}
