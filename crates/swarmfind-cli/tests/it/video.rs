//! `swarmfind video`: a run's frames as an animated GIF (read back with the
//! `gif` crate), an MP4 through ffmpeg when it is installed, clear errors.

use crate::{bin, temp_dir};

/// The robots' colours of `plot::frame` (members blue, free orange).
const MEMBER: [u8; 3] = [31, 119, 180];
const FREE: [u8; 3] = [255, 127, 14];

fn run_dir(name: &str) -> std::path::PathBuf {
    let dir = temp_dir(name);
    let out = dir.join("run");
    let status = bin()
        .args([
            "run",
            "scenarios/paper_fig10.toml",
            "--backend",
            "ideal",
            "--duration",
            "200",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR").to_owned() + "/../..")
        .status()
        .unwrap();
    assert!(status.success());
    out
}

#[test]
fn a_gif_holds_the_thinned_frames_with_the_robots_in_their_colours() {
    let run = run_dir("video-gif");
    let gif_path = run.join("run.gif");
    let out = bin()
        .arg("video")
        .arg(&run)
        .arg("--out")
        .arg(&gif_path)
        .args(["--max-frames", "50", "--width", "320", "--height", "240", "--fps", "10"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("(50 frames at 10 fps)"));
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(&gif_path).unwrap()).unwrap();
    assert_eq!((decoder.width(), decoder.height()), (320, 240));
    let mut frames = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!(frame.delay, 10, "hundredths of a second at 10 fps");
        frames.push(frame.buffer.to_vec());
    }
    // 201 recorded instants (0 to 200 s, every 1 s) thinned to 50.
    assert_eq!(frames.len(), 50);
    let count = |f: &[u8], c: [u8; 3]| f.chunks(4).filter(|p| p[..3] == c).count();
    // Seven robots of a few pixels each: some pixels of the robots' colours in
    // every frame, free robots in the first (the two free ones start apart)
    // and only members at the end (all members by 105 s).
    for f in &frames {
        assert!(count(f, MEMBER) + count(f, FREE) > 7, "the robots are drawn");
    }
    assert!(count(&frames[0], FREE) > 0);
    assert_eq!(count(frames.last().unwrap(), FREE), 0);
    assert_ne!(frames[0], *frames.last().unwrap(), "the robots moved");
}

#[test]
fn an_mp4_needs_ffmpeg_and_other_names_are_refused() {
    let run = run_dir("video-bad");
    let out = bin()
        .arg("video")
        .arg(&run)
        .arg("--out")
        .arg(run.join("run.avi"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("must end in .gif or .mp4"));
    assert!(!run.join("run.avi").exists());
    let mp4 = run.join("run.mp4");
    let out = bin().arg("video").arg(&run).arg("--out").arg(&mp4).output().unwrap();
    let ffmpeg = std::process::Command::new("ffmpeg").arg("-version").output().is_ok();
    if ffmpeg {
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        assert!(std::fs::metadata(&mp4).unwrap().len() > 0);
    } else {
        assert_eq!(out.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&out.stderr).contains("needs ffmpeg, which is not installed"));
        assert!(!mp4.exists());
    }
    let leftovers: Vec<_> = std::fs::read_dir(&run)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp."))
        .collect();
    assert!(leftovers.is_empty(), "no temporary file is left");
}
