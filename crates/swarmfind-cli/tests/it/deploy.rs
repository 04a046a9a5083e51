//! deploy/k8s/*.yaml and the Dockerfile they run (issue 14). The manifests are
//! parsed as YAML and the fields the shard arithmetic depends on are checked:
//! an Indexed Job whose `completions` equal SHARDS in both manifests, and whose
//! container script, run here by `sh` with a stand-in `swarmfind` that prints its
//! arguments, maps JOB_COMPLETION_INDEX I to `--shard I+1/N`; the merge Job joins
//! exactly those N directories. (Their validation against the Kubernetes schemas
//! is `.ci/k8s.sh`, with kubernetes-validate.)

use std::path::Path;
use std::process::Command;
use std::str::FromStr;

use swarmfind::sweep::{Shard, Sweep};
use yaml_rust2::{Yaml, YamlLoader};

fn docs(name: &str) -> Vec<Yaml> {
    let path = crate::common::root().join("deploy/k8s").join(name);
    let text = std::fs::read_to_string(&path).unwrap();
    YamlLoader::load_from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn of_kind<'a>(docs: &'a [Yaml], kind: &str) -> &'a Yaml {
    let found: Vec<&Yaml> = docs.iter().filter(|d| d["kind"].as_str() == Some(kind)).collect();
    assert_eq!(found.len(), 1, "one {kind}");
    found[0]
}

/// The Job's one container.
fn container(job: &Yaml) -> &Yaml {
    let containers = job["spec"]["template"]["spec"]["containers"]
        .as_vec()
        .expect("containers");
    assert_eq!(containers.len(), 1);
    &containers[0]
}

fn env(c: &Yaml, name: &str) -> String {
    c["env"]
        .as_vec()
        .expect("env")
        .iter()
        .find(|e| e["name"].as_str() == Some(name))
        .and_then(|e| e["value"].as_str())
        .unwrap_or_else(|| panic!("no env {name}"))
        .to_string()
}

/// Runs the container's `command` + `args` with `sh`, a stand-in `swarmfind` on
/// PATH that prints its arguments one per line, and the given environment.
fn run_script(dir: &Path, c: &Yaml, vars: &[(&str, String)]) -> Vec<String> {
    let command: Vec<&str> = c["command"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|y| y.as_str().unwrap())
        .collect();
    let args: Vec<&str> = c["args"]
        .as_vec()
        .unwrap()
        .iter()
        .map(|y| y.as_str().unwrap())
        .collect();
    assert_eq!(command, ["/bin/sh", "-c"]);
    assert_eq!(args.len(), 1);
    let fake = dir.join("swarmfind");
    std::fs::write(&fake, "#!/bin/sh\nfor a in \"$@\"; do echo \"$a\"; done\n").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let path = format!("{}:{}", dir.display(), std::env::var("PATH").unwrap_or_default());
    let out = Command::new(command[0])
        .args(&command[1..])
        .arg(args[0])
        .env_clear()
        .env("PATH", path)
        .envs(vars.iter().map(|(k, v)| (*k, v.as_str())))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect()
}

#[test]
fn the_indexed_job_runs_shard_index_plus_one_of_n_and_the_merge_joins_all_n() {
    let sweep_docs = docs("sweep-job.yaml");
    let job = of_kind(&sweep_docs, "Job");
    assert_eq!(job["apiVersion"].as_str(), Some("batch/v1"));
    let spec = &job["spec"];
    assert_eq!(spec["completionMode"].as_str(), Some("Indexed"));
    let n = spec["completions"].as_i64().expect("completions") as usize;
    let parallelism = spec["parallelism"].as_i64().expect("parallelism") as usize;
    assert!(n >= 1 && (1..=n).contains(&parallelism), "{n} {parallelism}");
    assert_eq!(spec["template"]["spec"]["restartPolicy"].as_str(), Some("Never"));
    let c = container(job);
    assert_eq!(env(c, "SHARDS"), n.to_string(), "SHARDS = completions");

    let dir = crate::common::temp_dir("k8s");
    let mut shards = Vec::new();
    for index in 0..n {
        let argv = run_script(
            &dir,
            c,
            &[
                ("JOB_COMPLETION_INDEX", index.to_string()),
                ("SHARDS", env(c, "SHARDS")),
            ],
        );
        let k = index + 1;
        assert_eq!(
            argv[..6],
            [
                "sweep".to_string(),
                "/etc/swarmfind/sweep.toml".into(),
                "--out".into(),
                format!("/data/sweep/shard-{k}"),
                "--shard".into(),
                format!("{k}/{n}"),
            ],
            "index {index}"
        );
        shards.push(Shard::from_str(&argv[5]).unwrap());
    }

    // The merge Job: the same N, the same image, the N shard directories in order.
    let merge_docs = docs("merge-job.yaml");
    let merge = of_kind(&merge_docs, "Job");
    let m = container(merge);
    assert_eq!(env(m, "SHARDS"), n.to_string(), "merge-job.yaml's SHARDS = completions");
    assert_eq!(m["image"], c["image"]);
    let argv = run_script(&dir, m, &[("SHARDS", env(m, "SHARDS"))]);
    let mut expect = vec!["merge".to_string(), "/data/sweep/merged".into()];
    expect.extend((1..=n).map(|k| format!("/data/sweep/shard-{k}")));
    assert_eq!(argv, expect);

    // Both mount the same claim, which the sweep manifest declares, at /data.
    let pvc = of_kind(&sweep_docs, "PersistentVolumeClaim");
    for j in [job, merge] {
        let vols = j["spec"]["template"]["spec"]["volumes"].as_vec().unwrap();
        let data = vols.iter().find(|v| v["name"].as_str() == Some("data")).unwrap();
        assert_eq!(data["persistentVolumeClaim"]["claimName"], pvc["metadata"]["name"]);
        let mounts = container(j)["volumeMounts"].as_vec().unwrap();
        assert!(
            mounts
                .iter()
                .any(|v| v["name"].as_str() == Some("data") && v["mountPath"].as_str() == Some("/data"))
        );
    }

    // The ConfigMap's sweep file is a valid sweep (its base where the image puts the
    // scenarios), and the N shards cover each of its runs exactly once.
    let cm = of_kind(&sweep_docs, "ConfigMap");
    let text = cm["data"]["sweep.toml"].as_str().unwrap();
    assert!(text.contains("/opt/swarmfind/scenarios/"));
    let here = text.replace(
        "/opt/swarmfind/scenarios/",
        &format!("{}/", crate::common::root().join("scenarios").display()),
    );
    let sweep = Sweep::from_toml(&here, "sweep.toml (ConfigMap)", &dir).unwrap_or_else(|e| panic!("{e}"));
    assert!(sweep.len() >= n, "{} runs for {n} shards", sweep.len());
    for id in 0..sweep.len() {
        assert_eq!(shards.iter().filter(|s| s.holds(id)).count(), 1, "run {id}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_dockerfile_builds_the_image_the_manifests_name() {
    let docker = std::fs::read_to_string(crate::common::root().join("Dockerfile")).unwrap();
    let froms: Vec<&str> = docker.lines().filter(|l| l.starts_with("FROM ")).collect();
    assert_eq!(froms.len(), 2, "two stages: {froms:?}");
    assert!(froms[0].ends_with(" AS build"), "{froms:?}");
    assert!(docker.contains("cargo build --release --locked --bin swarmfind"));
    assert!(docker.contains("COPY --from=build /src/target/release/swarmfind /usr/local/bin/swarmfind"));
    // The manifests' sweep file names its base under /opt/swarmfind/scenarios.
    assert!(docker.contains("COPY scenarios /opt/swarmfind/scenarios"));
    for name in ["sweep-job.yaml", "merge-job.yaml"] {
        let d = docs(name);
        let image = container(of_kind(&d, "Job"))["image"].as_str().unwrap().to_string();
        assert!(
            docker.contains(&format!("docker build -t {image} .")),
            "{name}: {image}"
        );
        assert_eq!(image, format!("swarmfind:{}", env!("CARGO_PKG_VERSION")));
    }
    // Every path the build stage copies exists, and the build context leaves target/ out.
    for line in docker
        .lines()
        .filter(|l| l.starts_with("COPY ") && !l.contains("--from"))
    {
        let parts: Vec<&str> = line.split_whitespace().collect();
        for src in &parts[1..parts.len() - 1] {
            assert!(crate::common::root().join(src).exists(), "{line}");
        }
    }
    let ignore = std::fs::read_to_string(crate::common::root().join(".dockerignore")).unwrap();
    assert!(ignore.lines().any(|l| l == "target/"));
}
