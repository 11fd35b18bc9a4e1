//! The checkpoint file round-trips exactly, and bad files are rejected with the field named.
#![allow(clippy::unwrap_used, reason = "test code")]

use std::collections::BTreeMap;

use policy::{Checkpoint, Linear, Mlp, Policy};

fn layer(inputs: usize, outputs: usize, seed: f32) -> Linear {
    Linear {
        inputs,
        outputs,
        weight: (0..inputs * outputs)
            .map(|i| ((i as f32 + seed) * 0.37).sin() * 0.1)
            .collect(),
        bias: (0..outputs)
            .map(|i| (i as f32 * 0.11 + seed).cos() * 0.01)
            .collect(),
    }
}

fn sample() -> Checkpoint {
    Checkpoint {
        actor: Mlp {
            layers: vec![layer(5, 8, 1.0), layer(8, 3, 2.0)],
        },
        critic: Mlp {
            layers: vec![layer(5, 8, 3.0), layer(8, 1, 4.0)],
        },
        obs_mean: vec![0.5, 0.1, -0.2, 0.0, 1.0],
        obs_std: vec![0.5, 1.0, 2.0, 0.02, 1.0],
        action_offset: vec![0.0, -1.57, 0.2],
        action_scale: vec![4.8, 6.5, 1.0],
        log_std: vec![0.05f32.ln(); 3],
        value_offset: 10.0,
        value_scale: 10.0,
        iteration: 42,
        samples: 123_456,
        config_hash: "abc123".into(),
        meta: BTreeMap::from([("character".to_string(), "humanoid3d".to_string())]),
    }
}

#[test]
fn save_load_round_trip() {
    let dir = std::env::temp_dir().join(format!("policy-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("ck.safetensors");
    let ck = sample();
    ck.save(&path).unwrap();
    let back = Checkpoint::load(&path).unwrap();
    assert_eq!(back, ck);
    assert_eq!(back.meta("character"), Some("humanoid3d"));
    // The policy's action is offset + scale · actor(normalised obs); check one by hand-free
    // composition against the MLP itself.
    let mut p = Policy::new(back);
    let obs = [0.7, 0.3, -1.0, 0.01, 2.0];
    let mut a = [0.0; 3];
    p.act(&obs, &mut a);
    let norm: Vec<f32> = obs
        .iter()
        .zip(&ck.obs_mean)
        .zip(&ck.obs_std)
        .map(|((o, m), s)| (o - m) / s)
        .collect();
    let mut mean = [0.0; 3];
    ck.actor
        .forward(&norm, 1, &mut mean, &mut [Vec::new(), Vec::new()]);
    for i in 0..3 {
        assert_eq!(a[i], ck.action_offset[i] + ck.action_scale[i] * mean[i]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_files_name_the_problem() {
    let dir = std::env::temp_dir().join(format!("policy-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("junk.safetensors");
    std::fs::write(&path, b"not a checkpoint").unwrap();
    let e = Checkpoint::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("junk.safetensors") && e.contains("not a safetensors checkpoint"),
        "{e}"
    );
    // A wrong-sized observation normaliser.
    let mut ck = sample();
    ck.obs_std.pop();
    let bytes = ck.to_bytes().unwrap();
    let e = Checkpoint::from_bytes(&bytes, std::path::Path::new("x.safetensors"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("obs_norm.std"), "{e}");
    let e = Checkpoint::load(&dir.join("missing.safetensors"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("missing.safetensors"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_same_checkpoint_is_the_same_bytes_and_reads_as_safetensors_does() {
    // Reproducible and exactly resumed runs compare checkpoint files byte for byte; the
    // safetensors crate's own writer puts the metadata in HashMap order, which changes from
    // process to process. Ours must be stable, and what the safetensors reader sees in it must
    // be what its own writer would have written.
    let mut ck = sample();
    ck.meta
        .insert("motion".into(), "a \"quoted\" C:\\path\twith tab".into());
    ck.meta.insert("run".into(), "walk".into());
    let bytes = ck.to_bytes().unwrap();
    assert_eq!(bytes, ck.to_bytes().unwrap());
    let mut reversed = ck.clone();
    reversed.meta = ck
        .meta
        .iter()
        .rev()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    assert_eq!(bytes, reversed.to_bytes().unwrap());
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    assert_eq!(n % 8, 0, "the header is padded to 8 bytes");
    let header = std::str::from_utf8(&bytes[8..8 + n]).unwrap();
    assert!(
        header.starts_with("{\"__metadata__\":{\"act_dim\":\"3\","),
        "{header}"
    );
    let back = Checkpoint::from_bytes(&bytes, std::path::Path::new("mem")).unwrap();
    assert_eq!(back, ck);
    assert_eq!(back.meta("motion"), Some("a \"quoted\" C:\\path\twith tab"));
    // The safetensors reader agrees tensor by tensor with the bytes we meant.
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let w = st.tensor("actor.l0.weight").unwrap();
    assert_eq!(w.shape(), [8, 5]);
    let first = f32::from_le_bytes(w.data()[..4].try_into().unwrap());
    assert_eq!(first, ck.actor.layers[0].weight[0]);
    assert_eq!(st.len(), 2 * 4 + 6);
}

/// The ONNX model of a checkpoint decodes back (prost) into the documented graph: one input
/// `observation` [batch, 5], outputs `action` [batch, 3] and `value` [batch, 1], the
/// normaliser, two Gemm/Relu/Gemm stacks and the scalings, every weight as an initializer
/// of the checkpoint's own values.
#[test]
fn onnx_model_holds_the_documented_graph() {
    use policy::onnx::{self, DimensionValue, ModelProto};
    use prost::Message;
    let ck = sample();
    let bytes = onnx::to_bytes(&onnx::model(&ck, true, "doc"));
    let m = ModelProto::decode(bytes.as_slice()).unwrap();
    assert_eq!((m.ir_version, m.opset_import[0].version), (8, 17));
    let g = m.graph.unwrap();
    let ops: Vec<&str> = g.node.iter().map(|n| n.op_type.as_str()).collect();
    assert_eq!(
        ops,
        [
            "Sub", "Div", "Gemm", "Relu", "Gemm", "Mul", "Add", "Gemm", "Relu", "Gemm", "Mul",
            "Add"
        ]
    );
    assert!(
        g.node
            .iter()
            .filter(|n| n.op_type == "Gemm")
            .all(|n| n.attribute.len() == 1
                && n.attribute[0].name == "transB"
                && n.attribute[0].i == 1)
    );
    let shape = |v: &onnx::ValueInfoProto| -> Vec<String> {
        v.r#type
            .as_ref()
            .unwrap()
            .tensor_type
            .as_ref()
            .unwrap()
            .shape
            .as_ref()
            .unwrap()
            .dim
            .iter()
            .map(|d| match d.value.as_ref().unwrap() {
                DimensionValue::DimParam(p) => p.clone(),
                DimensionValue::DimValue(n) => n.to_string(),
            })
            .collect()
    };
    assert_eq!(g.input[0].name, "observation");
    assert_eq!(shape(&g.input[0]), ["batch", "5"]);
    assert_eq!(
        (g.output[0].name.as_str(), shape(&g.output[0])),
        ("action", vec!["batch".to_string(), "3".into()])
    );
    assert_eq!(
        (g.output[1].name.as_str(), shape(&g.output[1])),
        ("value", vec!["batch".to_string(), "1".into()])
    );
    let init = |name: &str| {
        let t = g.initializer.iter().find(|t| t.name == name).unwrap();
        let v: Vec<f32> = t
            .raw_data
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
            .collect();
        (t.dims.clone(), v)
    };
    assert_eq!(init("obs_std"), (vec![5], ck.obs_std.clone()));
    assert_eq!(
        init("actor.l1.weight"),
        (vec![3, 8], ck.actor.layers[1].weight.clone())
    );
    assert_eq!(init("value_scale"), (vec![1], vec![10.0]));
    assert!(
        m.metadata_props
            .iter()
            .any(|p| p.key == "samples" && p.value == "123456")
    );
    // Without the critic: the action alone.
    let m = ModelProto::decode(onnx::to_bytes(&onnx::model(&ck, false, "")).as_slice()).unwrap();
    assert_eq!(m.graph.unwrap().output.len(), 1);
}
