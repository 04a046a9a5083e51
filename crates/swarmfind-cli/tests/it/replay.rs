//! `swarmfind replay` writes one self-contained page whose embedded data are the run's
//! (the page itself is tested in Chromium by `.ci/browser.sh`).

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_swarmfind");

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("swarmfind-replay-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn ok(args: &[&str]) -> String {
    let out = Command::new(BIN).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn unbase64(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let mut n = 0u32;
        for &c in chunk {
            n = n << 6 | if c == b'=' { 0 } else { val(c) as u32 };
        }
        out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    out
}

fn embedded(html: &str) -> serde_json::Value {
    let open = "<script id=\"swarmfind-data\" type=\"application/json\">";
    let a = html.find(open).expect("the data element") + open.len();
    let b = a + html[a..].find("</script>").unwrap();
    serde_json::from_str(&html[a..b]).expect("the embedded data are JSON")
}

fn check(dir: &Path, robots: usize, source_frames: usize, embedded_frames: usize) {
    let html = std::fs::read_to_string(dir.join("replay.html")).unwrap();
    for bad in ["http://", "https://", "src=", "<link", "import "] {
        assert!(!html.contains(bad), "self-contained: found `{bad}`");
    }
    let d = embedded(&html);
    assert_eq!(d["robots"], robots);
    assert_eq!(d["source_frames"], source_frames);
    assert_eq!(d["frames"], embedded_frames);
    let frames = d["frames"].as_u64().unwrap() as usize;
    let times = d["times"].as_array().unwrap();
    assert_eq!(times.len(), frames);
    let pos = unbase64(d["pos"].as_str().unwrap());
    assert_eq!(pos.len(), frames * robots * 8);
    let member = unbase64(d["member"].as_str().unwrap());
    assert_eq!(member.len(), frames * robots);

    // the last embedded frame is the last record of trajectory.csv
    let run = swarmfind::record::RunOutput::read(dir).unwrap();
    let tr = &run.trajectory;
    assert_eq!(times[frames - 1].as_f64().unwrap(), tr.times[tr.frames() - 1]);
    assert_eq!(times[0].as_f64().unwrap(), tr.times[0]);
    let last = &pos[(frames - 1) * robots * 8..];
    for i in 0..robots {
        let x = f32::from_le_bytes(last[i * 8..i * 8 + 4].try_into().unwrap());
        let y = f32::from_le_bytes(last[i * 8 + 4..i * 8 + 8].try_into().unwrap());
        let want = tr.position(tr.frames() - 1, i);
        assert_eq!((x, y), (want[0] as f32, want[1] as f32), "robot {i}");
        assert_eq!(member[(frames - 1) * robots + i] == 1, tr.member(tr.frames() - 1, i));
    }
}

#[test]
fn replay_pages_embed_the_run() {
    let dir = scratch("paper");
    let scenarios = crate::common::root().join("scenarios");
    // 301 records: all embedded
    let out = dir.join("fig6_7");
    let printed = ok(&[
        "run",
        scenarios.join("paper_fig6_7.toml").to_str().unwrap(),
        "--backend",
        "ideal",
        "--duration",
        "300",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--replay",
    ]);
    assert!(printed.contains("replay.html"));
    check(&out, 4, 301, 301);
    // 3001 records: thinned to 2000, the first and the last kept
    let out = dir.join("fig10");
    ok(&[
        "run",
        scenarios.join("paper_fig10.toml").to_str().unwrap(),
        "--backend",
        "ideal",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    std::fs::remove_file(out.join("replay.html")).ok();
    let printed = ok(&["replay", out.to_str().unwrap()]);
    assert_eq!(printed.trim(), format!("wrote {}", out.join("replay.html").display()));
    check(&out, 7, 3001, swarmfind::replay::MAX_FRAMES);

    // a compare directory is two runs: say which to replay
    let cmp = dir.join("cmp");
    std::fs::create_dir_all(cmp.join("rapier")).unwrap();
    std::fs::create_dir_all(cmp.join("ideal")).unwrap();
    let e = swarmfind::replay::write_replay(&cmp).unwrap_err().to_string();
    assert!(e.contains("DIR/rapier"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
