//! The object library: deterministic, agrees with its meshes, and behaves physically in MuJoCo.

use langgrasp::geometry::Vector3;
use langgrasp::objects::{
    Category, DEFAULT_SEED, Library, ObjectRecord, Split, Symmetry, TRAIN_PER_CATEGORY,
    generate_library, object_body, upright_pose,
};
use langgrasp::sim::mjcf::Element;
use langgrasp::sim::{RenderQuality, TABLE, World, WorldBuilder};
use std::path::{Path, PathBuf};

fn library_dir() -> PathBuf {
    Library::default_dir()
}

fn benchmark() -> Vec<ObjectRecord> {
    let lib = Library::load(&library_dir()).expect("objects/objects.json loads");
    lib.objects
        .into_iter()
        .filter(|o| o.split == Split::Benchmark)
        .collect()
}

#[test]
fn generating_twice_gives_identical_files() {
    let a = generate_library(7, 2);
    let b = generate_library(7, 2);
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!(
            x.meshes[0].is_watertight(),
            "{} visual mesh is not closed",
            x.record.id
        );
        assert_eq!(x.record, y.record);
        assert_eq!(x.collision_json, y.collision_json);
        for (m, n) in x.meshes.iter().zip(&y.meshes) {
            assert_eq!(m.to_obj("t"), n.to_obj("t"));
        }
    }
}

#[test]
fn committed_library_equals_a_fresh_generation() {
    let dir = library_dir();
    let fresh = generate_library(DEFAULT_SEED, TRAIN_PER_CATEGORY);
    let committed = Library::load(&dir).unwrap();
    let records: Vec<ObjectRecord> = fresh.iter().map(|o| o.record.clone()).collect();
    assert_eq!(
        committed.objects, records,
        "objects.json differs: run `langgrasp objects generate`"
    );
    for o in fresh.iter().filter(|o| o.record.split == Split::Benchmark) {
        let collision = std::fs::read_to_string(dir.join(&o.record.collision)).unwrap();
        assert_eq!(
            collision, o.collision_json,
            "{} collision differs",
            o.record.id
        );
        for (mesh, file) in o.meshes.iter().zip(&o.record.visual) {
            let text = std::fs::read_to_string(dir.join(file)).unwrap();
            let want = mesh.to_obj(&format!(
                "langgrasp object {} (canonical frame: y up, metres)",
                o.record.id
            ));
            assert!(text == want, "{file} differs from a fresh generation");
        }
    }
}

#[test]
fn splits_have_the_issue_counts_and_disjoint_instances() {
    let lib = Library::load(&library_dir()).unwrap();
    for c in Category::ALL {
        assert_eq!(lib.instances(Split::Benchmark, c).count(), 11, "{c}");
        assert!(lib.instances(Split::Train, c).count() >= 100, "{c}");
    }
    let bench_seeds: std::collections::HashSet<u64> = lib
        .instances(Split::Benchmark, Category::Mug)
        .map(|o| o.seed)
        .collect();
    assert!(
        lib.objects
            .iter()
            .filter(|o| o.split == Split::Train)
            .all(|o| !bench_seeds.contains(&o.seed))
    );
    // Colour alone is ambiguous somewhere: two benchmark mugs (and bowls, bottles) share one.
    for c in [Category::Bottle, Category::Bowl, Category::Mug] {
        let names: Vec<&str> = lib
            .instances(Split::Benchmark, c)
            .map(|o| o.colour.name.as_str())
            .collect();
        let dup = names
            .iter()
            .any(|n| names.iter().filter(|m| *m == n).count() > 1);
        assert!(dup, "no repeated colour among benchmark {c}s: {names:?}");
    }
}

fn obj_bounds(path: &Path) -> ([f64; 3], [f64; 3]) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for line in text.lines().filter(|l| l.starts_with("v ")) {
        let v: Vec<f64> = line[2..]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        for a in 0..3 {
            lo[a] = lo[a].min(v[a]);
            hi[a] = hi[a].max(v[a]);
        }
    }
    (lo, hi)
}

#[test]
fn metadata_agrees_with_the_meshes() {
    for o in benchmark() {
        let (lo, hi) = obj_bounds(&library_dir().join(&o.visual[0]));
        for a in 0..3 {
            assert!(
                (hi[a] - lo[a] - o.size[a]).abs() < 2e-5,
                "{} size[{a}]",
                o.id
            );
            assert!(
                (hi[a] + lo[a]).abs() < 2e-5,
                "{} not centred on axis {a}",
                o.id
            );
        }
        let diag = (o.size.iter().map(|s| s * s).sum::<f64>()).sqrt();
        assert!((diag - o.scale).abs() < 2e-5);
        let want = if o.category == Category::Mug {
            Symmetry::None
        } else {
            Symmetry::AboutY
        };
        assert_eq!(o.symmetry, want);
        // A mug's handle is on +x: its box reaches farther on +x than the body's radius.
        if o.category == Category::Mug {
            assert!(o.size[0] > o.size[2] + 0.01, "{} handle not along x", o.id);
        }
        assert!(
            !o.grasp.options.is_empty(),
            "{} has no gripper that fits",
            o.id
        );
        let height_cm = o.size[1] * 100.0;
        let range = match o.category {
            Category::Mug => 7.0..=13.0,
            Category::Bottle => 14.0..=33.0,
            Category::Can => 8.0..=17.0,
            Category::Bowl => 3.0..=12.0,
        };
        assert!(
            range.contains(&height_cm),
            "{} is {height_cm:.1} cm tall",
            o.id
        );
        if o.category == Category::Bowl {
            assert!(
                (0.10..=0.24).contains(&o.size[0]),
                "{} is {} m across",
                o.id,
                o.size[0]
            );
        }
    }
}

#[test]
fn committed_objects_folder_is_small() {
    fn size(p: &Path) -> u64 {
        if p.is_dir() {
            std::fs::read_dir(p)
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| !p.ends_with("train"))
                .map(|p| size(&p))
                .sum()
        } else {
            p.metadata().unwrap().len()
        }
    }
    let bytes = size(&library_dir());
    assert!(bytes <= 20 * 1024 * 1024, "objects/ holds {bytes} bytes");
}

fn world_with(o: &ObjectRecord, drop: f64, extra: Option<Element>) -> World {
    let mut builder = WorldBuilder::tabletop(RenderQuality::default());
    let pose = upright_pose(o, 0.7, 0.0, TABLE.top_z + drop, 0.3);
    let (assets, body) = object_body(&library_dir(), o, "object", &pose, None).unwrap();
    for a in assets {
        builder.add_asset(a);
    }
    builder.add_body(body);
    if let Some(e) = extra {
        builder.add_body(e);
    }
    builder.build().unwrap_or_else(|e| panic!("{}: {e}", o.id))
}

/// The angle between the object's canonical y axis and the world's z axis, degrees.
fn tilt_degrees(world: &World, body: usize) -> f64 {
    let m = world.data().xmat()[body];
    // Column 1 of the row-major rotation: the body's y axis in the world.
    let y = Vector3::new(m[1], m[4], m[7]);
    y.angle(&Vector3::z()).to_degrees()
}

#[test]
fn every_benchmark_instance_settles_upright_on_the_table() {
    for o in benchmark() {
        let mut world = world_with(&o, 0.005, None);
        let body = world.body_id("object").unwrap();
        world.step(500).unwrap_or_else(|e| panic!("{}: {e}", o.id));
        let tilt = tilt_degrees(&world, body);
        assert!(tilt < 3.0, "{} tilted {tilt:.1}°", o.id);
        let z = world.data().xpos()[body][2];
        let rest = TABLE.top_z + o.size[1] / 2.0;
        assert!(
            (z - rest).abs() < 0.004,
            "{} rests at {z:.4}, expected {rest:.4} (sunk or floating)",
            o.id
        );
        let speed: f64 = world.data().qvel()[..3]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        assert!(speed < 0.01, "{} still moving at {speed:.3} m/s", o.id);
    }
}

#[test]
fn a_ball_dropped_into_a_bowl_or_mug_ends_inside_below_the_rim() {
    for o in benchmark()
        .into_iter()
        .filter(|o| matches!(o.category, Category::Bowl | Category::Mug))
    {
        let top = TABLE.top_z + o.size[1] + 0.04;
        let ball = Element::new("body")
            .attr("name", "ball")
            .attr_vec("pos", &[0.7, 0.0, top])
            .child(Element::new("freejoint"))
            .child(
                Element::new("geom")
                    .attr("type", "sphere")
                    .attr("size", 0.01)
                    .attr("mass", 0.01),
            );
        let mut world = world_with(&o, 0.0, Some(ball));
        world.step(500).unwrap();
        let obj = world.body_id("object").unwrap();
        let b = world.body_id("ball").unwrap();
        let (p, c) = (world.data().xpos()[b], world.data().xpos()[obj]);
        let radial = ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt();
        let rim_z = c[2] + o.size[1] / 2.0;
        assert!(
            p[2] < rim_z - 0.01,
            "{}: ball at z {:.3}, rim at {rim_z:.3}",
            o.id,
            p[2]
        );
        assert!(p[2] > TABLE.top_z, "{}: ball fell through", o.id);
        assert!(
            radial < o.grasp.body_diameter / 2.0,
            "{}: ball {radial:.3} m off the axis",
            o.id
        );
    }
}

#[test]
fn a_broken_library_file_names_the_file_and_the_place() {
    let dir = std::env::temp_dir().join("langgrasp-broken-library");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("objects.json"),
        "{\"version\": 1, \"seed\": 3, \"objects\": [{\"id\": 5}]}",
    )
    .unwrap();
    let err = Library::load(&dir).unwrap_err().to_string();
    assert!(
        err.contains("objects.json") && err.contains("line 1"),
        "{err}"
    );
    let missing = Library::load(Path::new("/nonexistent/objects"))
        .unwrap_err()
        .to_string();
    assert!(
        missing.contains("/nonexistent/objects/objects.json"),
        "{missing}"
    );
}

#[test]
fn committed_contact_sheet_equals_a_fresh_render() {
    let dir = library_dir();
    let library = Library::load(&dir).unwrap();
    let sheet = langgrasp::objects::contact_sheet(&dir, &library, Split::Benchmark).unwrap();
    let fresh = std::env::temp_dir().join(format!("langgrasp-sheet-{}.png", std::process::id()));
    langgrasp::imaging::write_rgb_png(&fresh, sheet.width, sheet.height, &sheet.rgb).unwrap();
    let same =
        std::fs::read(&fresh).unwrap() == std::fs::read(dir.join("benchmark_sheet.png")).unwrap();
    let _ = std::fs::remove_file(&fresh);
    assert!(
        same,
        "objects/benchmark_sheet.png differs from a fresh render: run `langgrasp objects generate`"
    );
}
