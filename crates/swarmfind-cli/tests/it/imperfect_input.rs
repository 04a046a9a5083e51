//! A bad `[[events]]` entry: `swarmfind check` exits 2 and names the location.

use crate::bin;
use crate::common::FOUR;

#[test]
fn bad_events_exit_2_with_a_location() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(
        &file,
        format!("{FOUR}[[events]]\nt = 1.01\nkind = \"fail\"\nrobot = 0\n"),
    )
    .unwrap();
    let out = bin().arg("check").arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml:19:5") && err.contains("events[0].t"), "{err}");
}
