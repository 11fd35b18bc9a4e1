//! A checkpoint as an ONNX model: the actor with the observation normaliser folded in, so
//! that it takes the raw observation and gives the physical mean action exactly as
//! [`crate::Policy::act`] computes them, and optionally the critic's value as a second output
//! (as [`crate::Policy::value`]).
//!
//! The graph (opset 17, IR version 8, float32 throughout, a dynamic batch dimension named
//! `batch`):
//!
//! ```text
//! observation [batch, obs_dim]
//!   → Sub(obs_mean) → Div(obs_std)                          the normaliser
//!   → Gemm(W1, b1, transB = 1) → Relu → … → Gemm(Wn, bn, transB = 1)   the actor
//!   → Mul(action_scale) → Add(action_offset)               → action [batch, act_dim]
//! (normalised observation → the critic's Gemm/Relu stack → Mul(value_scale) → Add(value_offset)
//!                                                          → value [batch, 1])
//! ```
//!
//! The protobuf messages are the subset of `onnx.proto` (ONNX 1.x) the graph needs, written
//! here with their field numbers.

use crate::checkpoint::Checkpoint;
use crate::mlp::Mlp;

/// The ONNX operator set the graph uses.
pub const OPSET: i64 = 17;
/// The ONNX IR version written.
pub const IR_VERSION: i64 = 8;
/// The graph's input: raw observations.
pub const INPUT: &str = "observation";
/// The first output: physical mean actions.
pub const ACTION: &str = "action";
/// The second output (with the critic): values.
pub const VALUE: &str = "value";
/// The name of the dynamic batch dimension.
pub const BATCH: &str = "batch";

/// `TensorProto.DataType.FLOAT`.
const FLOAT: i32 = 1;
/// `AttributeProto.AttributeType.INT`.
const ATTRIBUTE_INT: i32 = 2;

/// `ModelProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct ModelProto {
    /// The IR version.
    #[prost(int64, tag = "1")]
    pub ir_version: i64,
    /// Operator sets.
    #[prost(message, repeated, tag = "8")]
    pub opset_import: Vec<OperatorSetIdProto>,
    /// Producer.
    #[prost(string, tag = "2")]
    pub producer_name: String,
    /// Producer version.
    #[prost(string, tag = "3")]
    pub producer_version: String,
    /// Documentation.
    #[prost(string, tag = "6")]
    pub doc_string: String,
    /// The graph.
    #[prost(message, optional, tag = "7")]
    pub graph: Option<GraphProto>,
    /// Free key-value metadata.
    #[prost(message, repeated, tag = "14")]
    pub metadata_props: Vec<StringStringEntryProto>,
}

/// `OperatorSetIdProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct OperatorSetIdProto {
    /// The domain ("" = the default ONNX operators).
    #[prost(string, tag = "1")]
    pub domain: String,
    /// Its version.
    #[prost(int64, tag = "2")]
    pub version: i64,
}

/// `StringStringEntryProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct StringStringEntryProto {
    /// Key.
    #[prost(string, tag = "1")]
    pub key: String,
    /// Value.
    #[prost(string, tag = "2")]
    pub value: String,
}

/// `GraphProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct GraphProto {
    /// Nodes, in topological order.
    #[prost(message, repeated, tag = "1")]
    pub node: Vec<NodeProto>,
    /// Name.
    #[prost(string, tag = "2")]
    pub name: String,
    /// Constant tensors (weights).
    #[prost(message, repeated, tag = "5")]
    pub initializer: Vec<TensorProto>,
    /// Documentation.
    #[prost(string, tag = "10")]
    pub doc_string: String,
    /// Inputs.
    #[prost(message, repeated, tag = "11")]
    pub input: Vec<ValueInfoProto>,
    /// Outputs.
    #[prost(message, repeated, tag = "12")]
    pub output: Vec<ValueInfoProto>,
}

/// `NodeProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct NodeProto {
    /// Input names.
    #[prost(string, repeated, tag = "1")]
    pub input: Vec<String>,
    /// Output names.
    #[prost(string, repeated, tag = "2")]
    pub output: Vec<String>,
    /// Node name.
    #[prost(string, tag = "3")]
    pub name: String,
    /// Operator.
    #[prost(string, tag = "4")]
    pub op_type: String,
    /// Attributes.
    #[prost(message, repeated, tag = "5")]
    pub attribute: Vec<AttributeProto>,
}

/// `AttributeProto` (integer attributes only).
#[derive(Clone, PartialEq, prost::Message)]
pub struct AttributeProto {
    /// Name.
    #[prost(string, tag = "1")]
    pub name: String,
    /// The integer value.
    #[prost(int64, tag = "3")]
    pub i: i64,
    /// `AttributeType`.
    #[prost(int32, tag = "20")]
    pub r#type: i32,
}

/// `TensorProto` (float data as raw little-endian bytes).
#[derive(Clone, PartialEq, prost::Message)]
pub struct TensorProto {
    /// Shape.
    #[prost(int64, repeated, tag = "1")]
    pub dims: Vec<i64>,
    /// `DataType`.
    #[prost(int32, tag = "2")]
    pub data_type: i32,
    /// Name.
    #[prost(string, tag = "8")]
    pub name: String,
    /// Values, little-endian.
    #[prost(bytes = "vec", tag = "9")]
    pub raw_data: Vec<u8>,
}

/// `ValueInfoProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct ValueInfoProto {
    /// Name.
    #[prost(string, tag = "1")]
    pub name: String,
    /// Type.
    #[prost(message, optional, tag = "2")]
    pub r#type: Option<TypeProto>,
    /// Documentation.
    #[prost(string, tag = "3")]
    pub doc_string: String,
}

/// `TypeProto` (tensors only).
#[derive(Clone, PartialEq, prost::Message)]
pub struct TypeProto {
    /// `tensor_type`.
    #[prost(message, optional, tag = "1")]
    pub tensor_type: Option<TensorTypeProto>,
}

/// `TypeProto.Tensor`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct TensorTypeProto {
    /// Element type (`DataType`).
    #[prost(int32, tag = "1")]
    pub elem_type: i32,
    /// Shape.
    #[prost(message, optional, tag = "2")]
    pub shape: Option<TensorShapeProto>,
}

/// `TensorShapeProto`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct TensorShapeProto {
    /// Dimensions.
    #[prost(message, repeated, tag = "1")]
    pub dim: Vec<Dimension>,
}

/// `TensorShapeProto.Dimension`.
#[derive(Clone, PartialEq, prost::Message)]
pub struct Dimension {
    /// A fixed size, or a named one.
    #[prost(oneof = "DimensionValue", tags = "1, 2")]
    pub value: Option<DimensionValue>,
}

/// `TensorShapeProto.Dimension.value`.
#[derive(Clone, PartialEq, prost::Oneof)]
pub enum DimensionValue {
    /// A fixed size.
    #[prost(int64, tag = "1")]
    DimValue(i64),
    /// A named (dynamic) size.
    #[prost(string, tag = "2")]
    DimParam(String),
}

/// The graph of `checkpoint` (see the module's documentation); `critic` adds the value
/// output. `doc` becomes the model's documentation string.
pub fn model(checkpoint: &Checkpoint, critic: bool, doc: &str) -> ModelProto {
    let mut g = Graph::default();
    g.constant(
        "obs_mean",
        vec![to_i64(checkpoint.obs_dim())],
        &checkpoint.obs_mean,
    );
    g.constant(
        "obs_std",
        vec![to_i64(checkpoint.obs_dim())],
        &checkpoint.obs_std,
    );
    g.node("Sub", &[INPUT, "obs_mean"], "centred", &[]);
    g.node("Div", &["centred", "obs_std"], "normalized", &[]);
    let mean = g.mlp("actor", &checkpoint.actor, "normalized");
    let act = to_i64(checkpoint.act_dim());
    g.constant("action_scale", vec![act], &checkpoint.action_scale);
    g.constant("action_offset", vec![act], &checkpoint.action_offset);
    g.node("Mul", &["action_scale", &mean], "scaled_action", &[]);
    g.node("Add", &["action_offset", "scaled_action"], ACTION, &[]);
    let mut outputs = vec![tensor_info(ACTION, checkpoint.act_dim())];
    if critic {
        let v = g.mlp("critic", &checkpoint.critic, "normalized");
        g.constant("value_scale", vec![1], &[checkpoint.value_scale]);
        g.constant("value_offset", vec![1], &[checkpoint.value_offset]);
        g.node("Mul", &["value_scale", &v], "scaled_value", &[]);
        g.node("Add", &["value_offset", "scaled_value"], VALUE, &[]);
        outputs.push(tensor_info(VALUE, 1));
    }
    let meta = [
        ("samples", checkpoint.samples.to_string()),
        ("iteration", checkpoint.iteration.to_string()),
        ("config_hash", checkpoint.config_hash.clone()),
    ];
    ModelProto {
        ir_version: IR_VERSION,
        opset_import: vec![OperatorSetIdProto {
            domain: String::new(),
            version: OPSET,
        }],
        producer_name: "deepmimic-rs".into(),
        producer_version: env!("CARGO_PKG_VERSION").into(),
        doc_string: doc.into(),
        graph: Some(GraphProto {
            node: g.nodes,
            name: "policy".into(),
            initializer: g.initializers,
            doc_string: String::new(),
            input: vec![tensor_info(INPUT, checkpoint.obs_dim())],
            output: outputs,
        }),
        metadata_props: meta
            .into_iter()
            .map(|(k, v)| StringStringEntryProto {
                key: k.into(),
                value: v,
            })
            .chain(checkpoint.meta.iter().map(|(k, v)| StringStringEntryProto {
                key: k.clone(),
                value: v.clone(),
            }))
            .collect(),
    }
}

/// The model as the bytes of an `.onnx` file.
pub fn to_bytes(model: &ModelProto) -> Vec<u8> {
    prost::Message::encode_to_vec(model)
}

fn to_i64(n: usize) -> i64 {
    i64::try_from(n).unwrap_or(i64::MAX)
}

/// A float tensor `[batch, width]`.
fn tensor_info(name: &str, width: usize) -> ValueInfoProto {
    ValueInfoProto {
        name: name.into(),
        r#type: Some(TypeProto {
            tensor_type: Some(TensorTypeProto {
                elem_type: FLOAT,
                shape: Some(TensorShapeProto {
                    dim: vec![
                        Dimension {
                            value: Some(DimensionValue::DimParam(BATCH.into())),
                        },
                        Dimension {
                            value: Some(DimensionValue::DimValue(to_i64(width))),
                        },
                    ],
                }),
            }),
        }),
        doc_string: String::new(),
    }
}

/// The graph as it is built.
#[derive(Default)]
struct Graph {
    nodes: Vec<NodeProto>,
    initializers: Vec<TensorProto>,
}

impl Graph {
    fn constant(&mut self, name: &str, dims: Vec<i64>, values: &[f32]) {
        self.initializers.push(TensorProto {
            dims,
            data_type: FLOAT,
            name: name.into(),
            raw_data: values.iter().flat_map(|v| v.to_le_bytes()).collect(),
        });
    }

    fn node(&mut self, op: &str, inputs: &[&str], output: &str, attributes: &[(&str, i64)]) {
        self.nodes.push(NodeProto {
            input: inputs.iter().map(|s| (*s).to_owned()).collect(),
            output: vec![output.to_owned()],
            name: output.to_owned(),
            op_type: op.into(),
            attribute: attributes
                .iter()
                .map(|(name, i)| AttributeProto {
                    name: (*name).to_owned(),
                    i: *i,
                    r#type: ATTRIBUTE_INT,
                })
                .collect(),
        });
    }

    /// `net` on `input`: Gemm (transB = 1, the weights as stored, `[outputs, inputs]`) and
    /// Relu between layers; returns the output's name.
    fn mlp(&mut self, prefix: &str, net: &Mlp, input: &str) -> String {
        let mut x = input.to_owned();
        let n = net.layers.len();
        for (i, layer) in net.layers.iter().enumerate() {
            let w = format!("{prefix}.l{i}.weight");
            let b = format!("{prefix}.l{i}.bias");
            self.constant(
                &w,
                vec![to_i64(layer.outputs), to_i64(layer.inputs)],
                &layer.weight,
            );
            self.constant(&b, vec![to_i64(layer.outputs)], &layer.bias);
            let y = format!("{prefix}.l{i}");
            self.node("Gemm", &[&x, &w, &b], &y, &[("transB", 1)]);
            x = if i + 1 < n {
                let r = format!("{prefix}.l{i}.relu");
                self.node("Relu", &[&y], &r, &[]);
                r
            } else {
                y
            };
        }
        x
    }
}
