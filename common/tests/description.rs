//! Every shipped scene has a scene description that survives the trip through
//! its TOML text, with meshes a renderer can draw.

use std::path::Path;

use wcsph_common::scene::load_scene;
use wcsph_common::view::{SceneDescription, describe};

#[test]
fn every_shipped_scene_describes_and_round_trips() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let scene = load_scene(&path, &[]).unwrap_or_else(|e| panic!("{e}"));
        let desc = describe(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // The ground, then one mesh per static boundary; one per moving wall; one per body.
        let moving = scene
            .boundary
            .iter()
            .filter(|b| b.motion().is_some())
            .count();
        assert_eq!(
            desc.statics.len(),
            1 + scene.boundary.len() - moving,
            "{}",
            path.display()
        );
        assert_eq!(desc.moving.len(), moving, "{}", path.display());
        assert_eq!(desc.bodies.len(), scene.body.len());
        let back = SceneDescription::from_toml(&desc.to_toml().unwrap()).unwrap();
        assert_eq!(back, desc, "{}", path.display());
        // The camera sees the domain's centre from outside the domain.
        let inside = (0..3).all(|a| {
            desc.camera.eye[a] > desc.domain_min[a] && desc.camera.eye[a] < desc.domain_max[a]
        });
        assert!(
            !inside,
            "{}: the default camera is inside the domain",
            path.display()
        );
        n += 1;
    }
    assert!(n >= 4);
}

#[test]
fn a_malformed_description_is_rejected_with_its_reason() {
    let scene = load_scene(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/default.toml"),
        &[],
    )
    .unwrap();
    let mut desc = describe(&scene).unwrap();
    desc.bodies[0].indices.push(99_999);
    desc.bodies[0].indices.extend([0, 1]);
    let err = SceneDescription::from_toml(&desc.to_toml().unwrap()).unwrap_err();
    assert!(err.contains("index 99999 out of range"), "{err}");
    desc.version = 99;
    let err = SceneDescription::from_toml(&desc.to_toml().unwrap()).unwrap_err();
    assert!(err.contains("version 99"), "{err}");
}
