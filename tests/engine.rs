//! The engine as a library (DESIGN.md §8): one engine on a device, posed with whatever the rig
//! can change, output buffers in mesh order, normals on the GPU, read-backs blocking and not.

use axdeform::BoundScene;
use axdeform::frames::hierarchy;
use axdeform::gpu::GpuEngine;
use axdeform::mesh::bbox_diagonal;
use axdeform::shapes;

use crate::common::{assert_close, gpu, rig};

#[test]
fn one_engine_follows_poses_that_change_anything_the_rig_can() {
    let Some(ctx) = gpu("one_engine_follows_poses_that_change_anything_the_rig_can") else { return };
    let mesh = shapes::tube(-0.1, 3.1, 0.25, 60, 12);
    let base = rig(r#"{"version":1,"samples_per_curve":512,"curves":[{"name":"rod","control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]]}]}"#);
    let scene = BoundScene::bind(base.clone(), mesh.positions.clone());
    let engine = GpuEngine::new(ctx, &base, &scene.bindings, &scene.rest_positions).unwrap();
    // Each pose is a rig value of the same curve with something else changed: more control
    // points and another degree, another frame method, keys added, moved and removed, handles.
    let poses = [
        r#""control_points":[[0,0,0],[1,0.5,0],[2,0.5,0],[3,0,0]]"#.to_owned(),
        r#""degree":5,"control_points":[[0,0,0],[0.4,0.3,0.1],[0.9,0.5,0],[1.3,0.2,-0.3],[1.8,-0.2,-0.2],[2.2,0,0.3],[2.6,0.4,0.1],[3,0.2,0]],
           "frames":{"method":"rotation_minimizing"},"twist":{"interpolation":"cubic","keys":[{"t":0.1,"degrees":0},{"t":0.6,"degrees":240}]}"#
            .to_owned(),
        r#""degree":2,"control_points":[[0,0,0],[1,-0.4,0.2],[2,0.3,0.5],[3,0,0.1],[3.5,0.2,0]],
           "frames":{"method":"frenet"},"twist":{"keys":[{"t":0.3,"degrees":-90},{"t":0.9,"degrees":30}]},"scale":{"keys":[{"t":0,"value":1},{"t":1,"value":0.5}]}"#
            .to_owned(),
        r#""control_points":[[0,0,0],[1,0,0],[2,0,0],[3,0,0]],"handles":[{"t":0.5,"position":[1.5,0.6,0.2],"twist_degrees":120}]"#
            .to_owned(),
    ];
    for (i, curve) in poses.iter().enumerate() {
        let pose = rig(&format!(r#"{{"version":1,"samples_per_curve":512,"curves":[{{"name":"rod",{curve}}}]}}"#));
        let (_, tables) = scene.pose(&pose).unwrap();
        let cpu = scene.deform_cpu(&tables);
        engine.pose(&hierarchy::resolve(&pose, &scene.rest_tables).unwrap()).unwrap_or_else(|e| panic!("pose {i}: {e}"));
        let got = engine.read_positions().unwrap();
        assert_close(&format!("pose {i}: {curve}"), &cpu, &got, 1e-5 * bbox_diagonal(&cpu));
    }
}
