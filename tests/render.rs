//! The camera, for real: MuJoCo renders through EGL on the CPU, and the images agree with the
//! scene's geometry.

use langgrasp::geometry::{CameraPose, Point3, Vector3};
use langgrasp::scene::default_world;
use langgrasp::sim::mjcf::Element;
use langgrasp::sim::props::DEFAULT_PROPS;
use langgrasp::sim::{
    CameraRig, DepthSensor, Frame, RenderQuality, Renderer, TABLE, World, WorldBuilder,
    axial_sigma, transparent_geoms,
};

fn render_default() -> (World, Frame) {
    let mut world = default_world(RenderQuality::default()).expect("default world builds");
    let mut renderer = Renderer::new(&world).expect("EGL renderer");
    let frame = renderer.render(&mut world).expect("frame");
    (world, frame)
}

fn world_point(frame: &Frame, u: u32, v: u32) -> Option<Point3> {
    let z = frame.depth_m[frame.index(u, v)];
    (z > 0.0).then(|| {
        frame
            .camera_actual
            .to_world(&frame.intrinsics.unproject(u as f64, v as f64, z as f64))
    })
}

#[test]
fn backprojected_depth_lands_on_the_table_and_the_ball_within_1_mm() {
    let (world, frame) = render_default();
    let table = world.body_id("table").unwrap() as u16;
    let ball = world.body_id("blue_ball").unwrap();
    let ball_centre = Point3::from(world.data().xpos()[ball]);
    let radius = DEFAULT_PROPS
        .iter()
        .find(|p| p.name == "blue_ball")
        .unwrap()
        .size[0];
    let top_geom = world
        .model()
        .geom_bodyid()
        .iter()
        .position(|&b| b as u16 == table)
        .unwrap() as i32;
    let (mut table_pixels, mut ball_pixels) = (0, 0);
    for v in 0..frame.intrinsics.height {
        for u in 0..frame.intrinsics.width {
            let i = frame.index(u, v);
            let Some(p) = world_point(&frame, u, v) else {
                continue;
            };
            if frame.instance[i] == table && frame.geom[i] == top_geom {
                // Where this pixel's ray meets the table-top plane, if inside the top (not its rim).
                let Some(expected) = ray_meets_table_top(&frame, u, v) else {
                    continue;
                };
                assert!(
                    (p - expected).norm() < 1e-3,
                    "table pixel ({u},{v}) at {p}, plane at {expected}"
                );
                table_pixels += 1;
            } else if frame.instance[i] as usize == ball {
                let off = ((p - ball_centre).norm() - radius).abs();
                assert!(off < 1e-3, "ball pixel ({u},{v}) {off} m off the sphere");
                ball_pixels += 1;
            }
        }
    }
    assert!(table_pixels > 100_000, "table covers {table_pixels} pixels");
    assert!(ball_pixels > 1_000, "ball covers {ball_pixels} pixels");
}

/// The point where pixel (u, v)'s ray meets the table top, at least 3 mm inside its edges.
fn ray_meets_table_top(frame: &Frame, u: u32, v: u32) -> Option<Point3> {
    let eye = frame.camera_actual.position();
    let dir =
        frame.camera_actual.world_from_camera.rotation * frame.intrinsics.ray(u as f64, v as f64);
    let s = (TABLE.top_z - eye.z) / dir.z;
    let hit = eye + dir * s;
    let inside = (0..2).all(|a| (hit[a] - TABLE.centre_xy[a]).abs() < TABLE.half_xy[a] - 0.003);
    (s > 0.0 && inside).then_some(hit)
}

#[test]
fn instance_image_agrees_with_ray_casting() {
    let (mut world, frame) = render_default();
    let k = frame.intrinsics;
    let eye = frame.camera_actual.position();
    let rotation = frame.camera_actual.world_from_camera.rotation;
    let mut pixels = Vec::new();
    let mut dirs = Vec::new();
    // A deterministic scatter over the whole image (a prime stride walks every row and column).
    let mut index = 7usize;
    for _ in 0..5000 {
        index = (index + 104_729) % k.pixel_count();
        let (u, v) = (
            (index % k.width as usize) as f64,
            (index / k.width as usize) as f64,
        );
        let d: Vector3 = rotation * k.ray(u, v);
        pixels.push(index);
        dirs.push([d.x, d.y, d.z]);
    }
    // The renderer shows geom groups 0–2 (MuJoCo's default); the rays see the same.
    let groups = [1u8, 1, 1, 0, 0, 0];
    let (hits, _) = world.data_mut().multi_ray(
        &[eye.x, eye.y, eye.z],
        &dirs,
        Some(&groups),
        true,
        None,
        100.0,
        None,
    );
    let bodies = world.model().geom_bodyid().to_vec();
    let agree = pixels
        .iter()
        .zip(&hits)
        .filter(|(i, hit)| frame.instance[**i] == hit.map_or(0, |g| bodies[g] as u16))
        .count();
    let fraction = agree as f64 / pixels.len() as f64;
    assert!(
        fraction >= 0.995,
        "instance image agrees with ray casting on {:.2}% of pixels",
        100.0 * fraction
    );
}

#[test]
fn two_renders_of_one_state_are_byte_identical() {
    let mut world = default_world(RenderQuality::default()).unwrap();
    let mut renderer = Renderer::new(&world).unwrap();
    let a = renderer.render(&mut world).unwrap();
    let b = renderer.render(&mut world).unwrap();
    assert_eq!(a.rgb, b.rgb);
    assert_eq!(
        a.depth_m.iter().map(|z| z.to_bits()).collect::<Vec<_>>(),
        b.depth_m.iter().map(|z| z.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(a.instance, b.instance);
    // A second renderer (new GL contexts) sees the same.
    let c = Renderer::new(&world).unwrap().render(&mut world).unwrap();
    assert_eq!(a.rgb, c.rgb);
    assert_eq!(a.instance, c.instance);
}

#[test]
fn depth_noise_is_fixed_by_the_seed() {
    let (world, frame) = render_default();
    let glass = transparent_geoms(world.model());
    let a = DepthSensor::d415(11).measure(&frame, &glass);
    let b = DepthSensor::d415(11).measure(&frame, &glass);
    let c = DepthSensor::d415(12).measure(&frame, &glass);
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn glass_mostly_returns_no_depth_and_edges_drop_out() {
    let (world, frame) = render_default();
    let glass_body = world.body_id("glass").unwrap() as u16;
    let measured = DepthSensor::d415(3).measure(&frame, &transparent_geoms(world.model()));
    let glass: Vec<usize> = (0..frame.instance.len())
        .filter(|&i| frame.instance[i] == glass_body)
        .collect();
    let returned = glass.iter().filter(|&&i| measured[i] > 0.0).count();
    assert!(glass.len() > 500, "glass covers {} pixels", glass.len());
    assert!(
        (returned as f64) < 0.35 * glass.len() as f64,
        "{returned} of {} glass pixels returned",
        glass.len()
    );
    let opaque_missing = (0..measured.len())
        .filter(|&i| {
            frame.depth_m[i] > 0.0 && measured[i] == 0.0 && frame.instance[i] != glass_body
        })
        .count();
    assert!(
        opaque_missing > 100,
        "only {opaque_missing} missing returns at depth edges"
    );
}

/// A world with a flat plate square to the optical axis, `distance` metres from the camera.
fn plate_world(distance: f64) -> World {
    let mut builder = WorldBuilder::tabletop(RenderQuality::default());
    let rig = CameraRig::d415_on_base();
    let centre = rig
        .actual
        .to_world(&Point3::new(0.0, 0.0, distance + 0.005));
    let q = rig.actual.world_from_camera.rotation;
    builder.add_body(
        Element::new("body")
            .attr("name", "plate")
            .attr_vec("pos", &[centre.x, centre.y, centre.z])
            .attr_vec("quat", &[q.w, q.i, q.j, q.k])
            .child(
                Element::new("geom")
                    .attr("type", "box")
                    .attr("size", "0.2 0.2 0.005")
                    .attr("rgba", "0.7 0.7 0.7 1"),
            ),
    );
    builder.build().unwrap()
}

#[test]
fn measured_noise_sigma_matches_the_model_at_0_8_m() {
    let mut world = plate_world(0.8);
    let plate = world.body_id("plate").unwrap() as u16;
    let frame = Renderer::new(&world).unwrap().render(&mut world).unwrap();
    let measured = DepthSensor::d415(5).measure(&frame, &transparent_geoms(world.model()));
    let residuals: Vec<f64> = (0..measured.len())
        .filter(|&i| frame.instance[i] == plate && measured[i] > 0.0)
        .map(|i| (measured[i] - frame.depth_m[i]) as f64)
        .collect();
    assert!(residuals.len() > 20_000);
    let n = residuals.len() as f64;
    let mean = residuals.iter().sum::<f64>() / n;
    let sigma = (residuals.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / n).sqrt();
    let expected = axial_sigma(0.8);
    assert!(
        (sigma / expected - 1.0).abs() < 0.05,
        "σ {sigma:.5} m, model {expected:.5} m"
    );
    assert!(mean.abs() < 1e-4, "noise mean {mean}");
    // and the exact depth of the plate is 0.8 m everywhere
    let exact = (0..measured.len())
        .filter(|&i| frame.instance[i] == plate)
        .map(|i| frame.depth_m[i])
        .fold(0.0f32, |m, z| m.max((z - 0.8).abs()));
    assert!(exact < 5e-4, "plate depth off by {exact}");
}

#[test]
fn camera_pose_from_mujoco_matches_the_rig() {
    let world = default_world(RenderQuality::default()).unwrap();
    let rig: CameraPose = CameraRig::d415_on_base().actual;
    let diff = rig.world_from_camera.inverse() * world.true_camera_pose().world_from_camera;
    assert!(diff.translation.vector.norm() < 1e-9 && diff.rotation.angle() < 1e-6);
}
