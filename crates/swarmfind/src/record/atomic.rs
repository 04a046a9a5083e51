//! Files that appear whole or not at all: written to a hidden temporary file
//! beside the target, synced, then renamed over it.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A file being written; [`AtomicFile::commit`] makes it visible.
pub struct AtomicFile {
    target: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
    /// A checkpoint points at the temporary file ([`AtomicFile::mark`]): it is
    /// kept when the file is abandoned, so that a run dropped after its
    /// checkpoint can still be resumed.
    marked: bool,
}

fn write_err(path: &Path) -> impl FnOnce(std::io::Error) -> Error + '_ {
    move |source| Error::Write {
        path: path.to_path_buf(),
        source,
    }
}

impl AtomicFile {
    /// Starts writing `target`.
    pub fn create(target: &Path) -> Result<Self> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = target.with_file_name(format!(".{name}.tmp.{}", std::process::id()));
        let file = File::create(&tmp).map_err(write_err(target))?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            tmp,
            writer: Some(BufWriter::with_capacity(1 << 16, file)),
            marked: false,
        })
    }

    /// Starts writing `target` with the first `len` bytes of `source` (the
    /// temporary file of an earlier process, or `target` itself as committed),
    /// for a run resumed from a checkpoint ([`AtomicFile::create_resumed`]).
    pub fn resume(target: &Path, source: &Path, len: u64) -> Result<Self> {
        use std::io::Read;
        let mut from = File::open(source).map_err(|e| Error::read(source, e))?;
        let mut me = AtomicFile::create_resumed(target)?;
        let copied = std::io::copy(&mut (&mut from).take(len), me.writer()).map_err(|e| Error::read(source, e))?;
        if copied != len {
            return Err(Error::bad_output(
                source,
                format!("holds {copied} bytes, and the checkpoint needs its first {len}"),
            ));
        }
        Ok(me)
    }

    /// Starts writing `target`, empty, for a run resumed from a checkpoint: the
    /// temporary file gets a name of its own (`.NAME.tmp.PID.rK`), so that it
    /// cannot be the earlier process's that the resumed run reads from.
    pub fn create_resumed(target: &Path) -> Result<Self> {
        static RESUMED: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        let k = RESUMED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let tmp = target.with_file_name(format!(".{name}.tmp.{}.r{k}", std::process::id()));
        let file = File::create(&tmp).map_err(write_err(target))?;
        Ok(AtomicFile {
            target: target.to_path_buf(),
            tmp,
            writer: Some(BufWriter::with_capacity(1 << 16, file)),
            marked: false,
        })
    }

    /// Flushes and syncs what was written so far, for a checkpoint: the name of
    /// the temporary file (in the target's directory) and its length in bytes,
    /// which [`AtomicFile::resume`] takes back. From then on the temporary
    /// file outlives an abandoned `AtomicFile` (a crash or a dropped run): the
    /// checkpoint needs it.
    pub fn mark(&mut self) -> Result<(String, u64)> {
        self.marked = true;
        let target = self.target.clone();
        let w = self.writer();
        w.flush().map_err(write_err(&target))?;
        let file = w.get_ref();
        file.sync_data().map_err(write_err(&target))?;
        let len = file.metadata().map_err(write_err(&target))?.len();
        let name = self
            .tmp
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        Ok((name, len))
    }

    /// The temporary file being written.
    pub fn tmp_path(&self) -> &Path {
        &self.tmp
    }

    /// The buffered writer.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer
            .as_mut()
            .expect("an AtomicFile is written only before commit")
    }

    /// The file's final path.
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// Flushes, syncs and renames the temporary file onto the target.
    pub fn commit(mut self) -> Result<()> {
        let w = self.writer.take().expect("commit once");
        let file = w.into_inner().map_err(|e| Error::Write {
            path: self.target.clone(),
            source: e.into_error(),
        })?;
        file.sync_all().map_err(write_err(&self.target))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.target).map_err(write_err(&self.target))
    }
}

/// Writes go to the temporary file (through its buffer), so that a writer that
/// owns its output (the Parquet writer) can own an `AtomicFile` and hand it back
/// for [`AtomicFile::commit`].
impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.writer().write(buf)
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.writer().write_all(buf)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer().flush()
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() && !self.marked {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `target` atomically.
pub fn write(target: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = AtomicFile::create(target)?;
    f.writer().write_all(bytes).map_err(write_err(target))?;
    f.commit()
}

/// Creates `dir` (and its parents) and removes temporary files that a killed run left in it.
pub fn prepare_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(write_err(dir))?;
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') && name.contains(".tmp.") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
    // Probe that the directory takes files at all, so the error names it.
    let probe = dir.join(format!(".probe.tmp.{}", std::process::id()));
    File::create(&probe).map_err(write_err(dir))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nothing_visible_until_commit() {
        let dir = std::env::temp_dir().join(format!("swarmfind-atomic-{}", std::process::id()));
        prepare_dir(&dir).unwrap();
        let target = dir.join("a.txt");
        write(&target, b"old").unwrap();
        let mut f = AtomicFile::create(&target).unwrap();
        f.writer().write_all(b"new, half").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        drop(f); // abandoned: the old file stays, the temporary goes
        assert_eq!(std::fs::read(&target).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        let mut f = AtomicFile::create(&target).unwrap();
        f.writer().write_all(b"new").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
