//! What decides a run's results — its versions, methods and scenes — checked before a run is
//! resumed, merged or compared; and the record of how a run was made (run.json).

use crate::method::Method;
use crate::scene::SceneFile;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The versions a run's results depend on: a change in any may change episodes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Versions {
    /// This crate's version.
    pub langgrasp: String,
    /// MuJoCo's version, as the loaded library reports it.
    pub mujoco: String,
    /// ONNX Runtime's version (the fetched library's).
    pub onnxruntime: String,
    /// sha256 of every model file a stage may read: the models folder's `*.onnx`, the
    /// language model's files, and any `segmenter=`/`estimator=` file of a composition.
    pub models: BTreeMap<String, String>,
}

/// A method as a run records it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MethodRecord {
    /// Its name in the tables.
    pub name: String,
    /// Its stages, in the `--compose` syntax.
    pub composition: String,
}

/// A scene as a run records it.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SceneRecord {
    /// The file stem, e.g. `scene_01`.
    pub name: String,
    /// The seed it was generated from.
    pub seed: u64,
    /// sha256 of the scene file's bytes.
    pub sha256: String,
    /// Episodes it gives per method (its instructions).
    pub instructions: usize,
}

/// Everything that decides a run's episodes.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Identity {
    /// The versions.
    pub versions: Versions,
    /// The methods, in table order.
    pub methods: Vec<MethodRecord>,
    /// Every scene of the whole run (a shard runs part of them), in run order.
    pub scenes: Vec<SceneRecord>,
}

/// The lowercase hex sha256 of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The first twelve characters of a digest, for messages (the whole text if shorter: a
/// hand-edited record must not make a message panic).
pub fn short(digest: &str) -> &str {
    digest.get(..12).unwrap_or(digest)
}

fn file_sha256(path: &Path) -> std::io::Result<String> {
    std::fs::read(path).map(|b| sha256_hex(&b))
}

/// The model files a run's stages may read, under the names a record gives them.
fn model_files(models_dir: &Path, methods: &[Method]) -> Vec<(String, PathBuf)> {
    let mut files: Vec<(String, PathBuf)> = std::fs::read_dir(models_dir)
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "onnx"))
                .map(|p| {
                    let name = p.file_name().unwrap_or_default().to_string_lossy();
                    (format!("models/{name}"), p.clone())
                })
                .collect()
        })
        .unwrap_or_default();
    let language = crate::native::deps_dir().join("minilm");
    for name in ["model.onnx", "tokenizer.json"] {
        files.push((format!("minilm/{name}"), language.join(name)));
    }
    for m in methods {
        for p in [&m.composition.segmenter, &m.composition.estimator]
            .into_iter()
            .flatten()
        {
            files.push((p.display().to_string(), p.clone()));
        }
    }
    files.retain(|(_, p)| p.is_file());
    files
}

impl Versions {
    /// The versions of this build, with the sha256 of the model files it would read.
    pub fn current(models_dir: &Path, methods: &[Method]) -> std::io::Result<Versions> {
        let models = model_files(models_dir, methods)
            .into_iter()
            .map(|(name, path)| Ok((name, file_sha256(&path)?)))
            .collect::<std::io::Result<_>>()?;
        Ok(Versions {
            langgrasp: env!("CARGO_PKG_VERSION").to_string(),
            mujoco: crate::sim::mujoco_version(),
            onnxruntime: crate::native::ORT_VERSION.to_string(),
            models,
        })
    }

    /// How `other` differs from these, one phrase per difference (empty when equal).
    pub fn differences(&self, other: &Versions) -> Vec<String> {
        let mut out = Vec::new();
        for (what, a, b) in [
            ("langgrasp", &self.langgrasp, &other.langgrasp),
            ("MuJoCo", &self.mujoco, &other.mujoco),
            ("ONNX Runtime", &self.onnxruntime, &other.onnxruntime),
        ] {
            if a != b {
                out.push(format!("{what} {a} vs {b}"));
            }
        }
        let names: std::collections::BTreeSet<&String> =
            self.models.keys().chain(other.models.keys()).collect();
        for name in names {
            match (self.models.get(name), other.models.get(name)) {
                (Some(a), Some(b)) if a != b => out.push(format!(
                    "{name} differs (sha256 {}… vs {}…)",
                    short(a),
                    short(b)
                )),
                (Some(_), None) => out.push(format!("{name} only in the first")),
                (None, Some(_)) => out.push(format!("{name} only in the second")),
                _ => {}
            }
        }
        out
    }
}

/// The records of `scenes`, loaded from `dir` (file stem → file).
pub fn scene_records(
    dir: &Path,
    scenes: &[(String, SceneFile)],
) -> std::io::Result<Vec<SceneRecord>> {
    scenes
        .iter()
        .map(|(name, scene)| {
            Ok(SceneRecord {
                name: name.clone(),
                seed: scene.seed,
                sha256: file_sha256(&dir.join(format!("{name}.json")))?,
                instructions: scene.instructions.len(),
            })
        })
        .collect()
}

/// The records of `methods`.
pub fn method_records(methods: &[Method]) -> Vec<MethodRecord> {
    methods
        .iter()
        .map(|m| MethodRecord {
            name: m.name.clone(),
            composition: m.composition.to_string(),
        })
        .collect()
}

impl Identity {
    /// How `other`'s methods and scenes differ from these, naming them (empty when equal).
    pub fn input_differences(&self, other: &Identity) -> Vec<String> {
        let mut out = Vec::new();
        let names = |m: &[MethodRecord]| m.iter().map(|m| m.name.clone()).collect::<Vec<_>>();
        if names(&self.methods) != names(&other.methods) {
            out.push(format!(
                "methods {} vs {}",
                names(&self.methods).join(","),
                names(&other.methods).join(",")
            ));
        } else {
            for (a, b) in self.methods.iter().zip(&other.methods) {
                if a.composition != b.composition {
                    out.push(format!(
                        "method {} is {} vs {}",
                        a.name, a.composition, b.composition
                    ));
                }
            }
        }
        let scene_names = |s: &[SceneRecord]| s.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
        if scene_names(&self.scenes) != scene_names(&other.scenes) {
            out.push(format!(
                "scenes {} vs {}",
                scene_names(&self.scenes).join(","),
                scene_names(&other.scenes).join(",")
            ));
        } else {
            for (a, b) in self.scenes.iter().zip(&other.scenes) {
                if a != b {
                    out.push(format!(
                        "{} differs (seed {} vs {}, sha256 {}… vs {}…)",
                        a.name,
                        a.seed,
                        b.seed,
                        short(&a.sha256),
                        short(&b.sha256)
                    ));
                }
            }
        }
        out
    }

    /// Episodes of the whole run.
    pub fn episode_count(&self) -> usize {
        self.scenes.iter().map(|s| s.instructions).sum::<usize>() * self.methods.len()
    }
}

/// The source tree's git commit and whether it had uncommitted changes, when git can tell.
pub fn git_state() -> serde_json::Value {
    let git = |args: &[&str]| {
        std::process::Command::new("git")
            .arg("-C")
            .arg(env!("CARGO_MANIFEST_DIR"))
            .args(args)
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    match git(&["rev-parse", "HEAD"]) {
        Some(commit) => serde_json::json!({
            "commit": commit,
            "dirty": git(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty()),
        }),
        None => serde_json::Value::Null,
    }
}

/// The machine: cores, CPU model, OS.
pub fn machine() -> serde_json::Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_default();
    serde_json::json!({
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "cpu": cpu,
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sha256_of_a_known_text() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }

    #[test]
    fn a_hand_edited_short_digest_is_named_not_a_panic() {
        let scene = |sha: &str| SceneRecord {
            name: "scene_01".into(),
            seed: 1,
            sha256: sha.into(),
            instructions: 3,
        };
        let a = Identity {
            versions: Versions {
                langgrasp: "0.1.0".into(),
                mujoco: "3.17.0".into(),
                onnxruntime: "1.31.1".into(),
                models: [("models/pose.onnx".to_string(), "é".into())].into(),
            },
            methods: Vec::new(),
            scenes: vec![scene("abc")],
        };
        let mut b = a.clone();
        b.scenes[0] = scene(&"f".repeat(64));
        b.versions
            .models
            .insert("models/pose.onnx".into(), "0".repeat(64));
        assert!(a.input_differences(&b)[0].contains("sha256 abc… vs ffffffffffff…"));
        assert!(a.versions.differences(&b.versions)[0].contains("sha256 é… vs 000000000000…"));
    }

    #[test]
    fn version_differences_name_the_model_file() {
        let v = Versions {
            langgrasp: "0.1.0".into(),
            mujoco: "3.17.0".into(),
            onnxruntime: "1.31.1".into(),
            models: [("models/pose.onnx".to_string(), "a".repeat(64))].into(),
        };
        let mut w = v.clone();
        assert!(v.differences(&w).is_empty());
        w.models.insert("models/pose.onnx".into(), "b".repeat(64));
        w.mujoco = "3.18.0".into();
        let d = v.differences(&w);
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(d[0].contains("MuJoCo 3.17.0 vs 3.18.0"));
        assert!(d[1].contains("models/pose.onnx differs"));
    }
}
