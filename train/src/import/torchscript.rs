//! The actor of a TorchScript policy (`train import --torchscript policy.pt`), as Isaac Lab's
//! exporter (`export_policy_as_jit`, `_TorchPolicyExporter`) writes one: a zip archive whose
//! `data.pkl` holds the module tree and whose `data/N` entries hold the tensors, read without PyTorch
//! (`docs/design.md`, "Checkpoint import").
//!
//! What the module tree may be:
//! - the exporter: a module with an `actor` and a `normalizer` (or the actor alone); an actor that is
//!   rsl_rl's newer `MLPModel` holds its layers in `mlp` and its normaliser in `obs_normalizer`;
//! - the actor: a `Sequential` (or a subclass, rsl_rl's `MLP`) whose children `0, 1, ...` are
//!   `Linear` layers with an `ELU` between each; the ELU's `alpha` is read from the archive's code
//!   and must be 1, the controller's; `ReLU`, `Tanh` and any other child are refused by name;
//! - the normaliser: `Identity`, or rsl_rl's `EmpiricalNormalization` (`_mean`, `_std`, `eps`),
//!   whose `eps` is folded into the standard deviation as its `forward` divides by `std + eps`.
//!
//! Tensors may be float32 or float64 (cast to float32: the controller's arithmetic). A wrapper with
//! its own pre- and post-processing code (the reference's `PreprocessPolicyWrapper`) is refused with
//! the name of the exported policy it wraps.

use std::io::Read;
use std::path::Path;

use super::checkpoint::{Actor, LinearLayer};
use super::pickle::{self, TensorRef, Value};
use crate::TrainError;

/// The largest archive entry read into memory, bytes (a policy's largest tensor is about 0.6 MB).
const MAX_ENTRY_BYTES: u64 = 256 << 20;

/// An open TorchScript archive.
struct Archive {
    zip: zip::ZipArchive<std::fs::File>,
    /// The folder every entry is under (`policy/`, `distilled_policy/`).
    root: String,
}

impl Archive {
    fn open(path: &Path) -> Result<Self, String> {
        let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
        let zip = zip::ZipArchive::new(file).map_err(|e| format!("not a zip archive: {e}"))?;
        let names = zip
            .file_names()
            .map(|n| n.map(|n| n.into_owned()))
            .collect::<Result<Vec<String>, _>>()
            .map_err(|e| format!("an entry name: {e}"))?;
        let data_pkl: Vec<&String> = names
            .iter()
            .filter(|n| n.ends_with("/data.pkl") && n.matches('/').count() == 1)
            .collect();
        let [data_pkl] = &data_pkl[..] else {
            return Err(format!(
                "{} top-level data.pkl entries; a TorchScript archive has one",
                data_pkl.len()
            ));
        };
        let root = data_pkl.trim_end_matches("data.pkl").to_owned();
        if !names.iter().any(|n| n.starts_with(&format!("{root}code/"))) {
            return Err(
                "no code/ in the archive: this is a torch.save checkpoint, not a TorchScript \
                 export (import it with --rsl-rl)"
                    .into(),
            );
        }
        Ok(Archive { zip, root })
    }

    fn entry(&mut self, name: &str) -> Result<Option<Vec<u8>>, String> {
        let full = format!("{}{name}", self.root);
        let mut file = match self.zip.by_name(&full) {
            Ok(f) => f,
            Err(zip::result::ZipError::FileNotFound) => return Ok(None),
            Err(e) => return Err(format!("{full}: {e}")),
        };
        if file.size() > MAX_ENTRY_BYTES {
            return Err(format!("{full} is {} bytes", file.size()));
        }
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes)
            .map_err(|e| format!("{full}: {e}"))?;
        Ok(Some(bytes))
    }

    /// The tensor's values, row-major, as float32.
    fn floats(&mut self, t: &TensorRef, what: &str) -> Result<Vec<f32>, String> {
        let width = match t.storage_type.as_str() {
            "FloatStorage" => 4,
            "DoubleStorage" => 8,
            other => return Err(format!("{what} is a {other}; float32 or float64 expected")),
        };
        let n = t
            .shape
            .iter()
            .try_fold(1usize, |a, &d| a.checked_mul(d))
            .ok_or_else(|| format!("{what} has a shape {:?} too large", t.shape))?;
        let mut expect = 1;
        for (&d, &s) in t.shape.iter().zip(&t.stride).rev() {
            if d > 1 && s != expect {
                return Err(format!(
                    "{what} has strides {:?} for shape {:?}: not contiguous",
                    t.stride, t.shape
                ));
            }
            expect *= d;
        }
        if t.offset
            .checked_add(n)
            .is_none_or(|end| end > t.storage_len)
        {
            return Err(format!("{what} reaches past its storage"));
        }
        // Bounded by the largest entry read, so the byte offsets below cannot overflow.
        if t.storage_len > MAX_ENTRY_BYTES as usize / width {
            return Err(format!(
                "{what}'s storage of {} elements is too large",
                t.storage_len
            ));
        }
        let bytes = self
            .entry(&format!("data/{}", t.key))?
            .ok_or_else(|| format!("{what}: no data/{} in the archive", t.key))?;
        let (start, len) = (t.offset * width, n * width);
        let body = bytes
            .get(start..start + len)
            .ok_or_else(|| format!("{what}: data/{} is shorter than its tensor", t.key))?;
        Ok(if width == 4 {
            body.chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect()
        } else {
            body.chunks_exact(8)
                .map(|c| {
                    f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]) as f32
                })
                .collect()
        })
    }

    /// The ELU's `alpha`, from the class's code (`alpha : Final[float] = 1.`): TorchScript keeps a
    /// module's constants there, not in the pickle.
    fn elu_alpha(&mut self, class: &str) -> Result<f64, String> {
        let (module, name) = class.rsplit_once('.').unwrap_or(("", class));
        let file = format!("code/{}.py", module.replace('.', "/"));
        let code = self
            .entry(&file)?
            .ok_or_else(|| format!("no {file} in the archive: ELU's alpha cannot be read"))?;
        let code = String::from_utf8_lossy(&code);
        let body = code
            .split("\nclass ")
            .find(|c| {
                c.trim_start_matches("class ")
                    .starts_with(&format!("{name}("))
            })
            .ok_or_else(|| format!("{file} has no class {name}"))?;
        let value = body
            .lines()
            .find_map(|l| l.trim().strip_prefix("alpha : Final[float] ="))
            .ok_or_else(|| format!("class {name} in {file} states no alpha"))?;
        value
            .trim()
            .parse()
            .map_err(|_| format!("ELU's alpha {:?} is not a number", value.trim()))
    }
}

/// Whether the file at `path` is a TorchScript archive (for the hint of an importer that is not).
pub(super) fn is_torchscript(path: &Path) -> bool {
    Archive::open(path).is_ok()
}

/// The last part of a TorchScript class name, with its mangling (`___torch_mangle_3`) dropped.
fn short_name(class: &str) -> &str {
    class.rsplit('.').next().unwrap_or(class)
}

fn object<'a>(v: &'a Value, what: &str) -> Result<(&'a str, &'a Value), String> {
    match v {
        Value::Object(class, state) => Ok((class, state)),
        other => Err(format!("{what} is {other:?}, not a module")),
    }
}

fn tensor<'a>(state: &'a Value, name: &str, what: &str) -> Result<&'a TensorRef, String> {
    match state.get(name) {
        Some(Value::Tensor(t)) => Ok(t),
        Some(Value::None) | None => Err(format!("{what} has no {name}")),
        Some(other) => Err(format!("{what}.{name} is {other:?}, not a tensor")),
    }
}

/// The numbered children of a `Sequential`'s state, in order.
fn children(state: &Value) -> Vec<(usize, &Value)> {
    let Value::Dict(entries) = state else {
        return Vec::new();
    };
    let mut out: Vec<(usize, &Value)> = entries
        .iter()
        .filter_map(|(k, v)| match k {
            Value::Str(s) => Some((s.parse().ok()?, v)),
            _ => None,
        })
        .collect();
    out.sort_by_key(|(i, _)| *i);
    out
}

/// The attributes of a state that are exported policies themselves (modules with an `actor`), as
/// `name (class)`, for the error that refuses their wrapper.
fn wrapped_policies(state: &Value) -> Vec<String> {
    let Value::Dict(entries) = state else {
        return Vec::new();
    };
    entries
        .iter()
        .filter_map(|(k, v)| match (k, v) {
            (Value::Str(k), Value::Object(c, s)) if s.get("actor").is_some() => {
                Some(format!("{k} ({})", short_name(c)))
            }
            _ => None,
        })
        .collect()
}

/// Reads the actor of the TorchScript archive at `path` (the module doc says what it may hold).
pub fn read_torchscript_actor(path: &Path) -> Result<Actor, TrainError> {
    read(path).map_err(|e| TrainError::malformed(path, e))
}

fn read(path: &Path) -> Result<Actor, String> {
    let mut archive = Archive::open(path)?;
    let pkl = archive.entry("data.pkl")?.ok_or("no data.pkl")?;
    let root = pickle::read(&pkl).map_err(|e| format!("data.pkl: {e}"))?;
    let (root_class, root_state) = object(&root, "the archive's root")?;
    let (actor, normaliser) = match root_state.get("actor") {
        Some(actor) => (actor, root_state.get("normalizer")),
        None if !children(root_state).is_empty() => (&root, None),
        None => {
            let wrapped = wrapped_policies(root_state);
            return Err(format!(
                "the root module is a {}, with no actor: not an exported policy{}",
                short_name(root_class),
                if wrapped.is_empty() {
                    String::new()
                } else {
                    format!(
                        "; it wraps {} with pre- and post-processing code of its own, which this \
                         importer does not run: import the wrapped policy's own file",
                        wrapped.join(", ")
                    )
                }
            ));
        }
    };
    // rsl_rl's newer `MLPModel` keeps its layers in `mlp` and its normaliser in `obs_normalizer`.
    let (actor, inner) = match actor {
        Value::Object(_, state) if children(state).is_empty() && state.get("mlp").is_some() => (
            state.get("mlp").unwrap_or(actor),
            state.get("obs_normalizer"),
        ),
        _ => (actor, None),
    };
    let is_identity =
        |n: &&Value| matches!(n, Value::Object(class, _) if short_name(class) == "Identity");
    let normaliser = match (
        normaliser.filter(|n| !is_identity(n)),
        inner.filter(|n| !is_identity(n)),
    ) {
        (Some(_), Some(_)) => {
            return Err(
                "both the exporter and its actor hold a normaliser; one is expected".into(),
            );
        }
        (outer, inner) => outer.or(inner),
    };
    let layers = read_layers(&mut archive, actor)?;
    let normaliser = match normaliser {
        None => None,
        Some(n) => read_normaliser(&mut archive, n, layers[0].inputs)?,
    };
    Ok(Actor { layers, normaliser })
}

fn read_layers(archive: &mut Archive, actor: &Value) -> Result<Vec<LinearLayer>, String> {
    let (class, state) = object(actor, "the actor")?;
    let kids = children(state);
    if kids.is_empty() {
        return Err(format!(
            "the actor is a {} without numbered children; a Sequential of Linear and ELU layers \
             is expected",
            short_name(class)
        ));
    }
    let mut layers: Vec<LinearLayer> = Vec::new();
    let mut activated = true;
    for (i, child) in kids {
        let (class, state) = object(child, &format!("actor.{i}"))?;
        let what = format!("actor.{i} ({})", short_name(class));
        match short_name(class) {
            "Linear" => {
                if !activated {
                    return Err(format!("{what} follows a Linear without an activation"));
                }
                let w = tensor(state, "weight", &what)?;
                let b = tensor(state, "bias", &what)?;
                let [n_out, n_in] = w.shape[..] else {
                    return Err(format!(
                        "{what}.weight has shape {:?}, not [out, in]",
                        w.shape
                    ));
                };
                if b.shape != [n_out] {
                    return Err(format!(
                        "{what}.bias has shape {:?}, not [{n_out}]",
                        b.shape
                    ));
                }
                if let Some(prev) = layers.last()
                    && prev.outputs != n_in
                {
                    return Err(format!(
                        "{what} takes {n_in} inputs, the layer before gives {}",
                        prev.outputs
                    ));
                }
                layers.push(LinearLayer {
                    weight: archive.floats(w, &format!("{what}.weight"))?,
                    bias: archive.floats(b, &format!("{what}.bias"))?,
                    inputs: n_in,
                    outputs: n_out,
                });
                activated = false;
            }
            "ELU" => {
                if activated {
                    return Err(format!("{what} does not follow a Linear"));
                }
                let alpha = archive.elu_alpha(class)?;
                if alpha != 1.0 {
                    return Err(format!(
                        "{what} has alpha {alpha}; the controller's ELU has alpha 1"
                    ));
                }
                activated = true;
            }
            other => {
                return Err(format!(
                    "{what}: a {other} layer; the controller runs Linear layers with ELU between \
                     them"
                ));
            }
        }
    }
    if activated {
        return Err("the actor ends with an activation, not a Linear layer".into());
    }
    Ok(layers)
}

/// A normaliser's mean and divisor (`std + eps`).
type MeanAndDivisor = (Vec<f32>, Vec<f32>);

fn read_normaliser(
    archive: &mut Archive,
    normaliser: &Value,
    n_in: usize,
) -> Result<Option<MeanAndDivisor>, String> {
    let (class, state) = object(normaliser, "the normalizer")?;
    if short_name(class) == "Identity" {
        return Ok(None);
    }
    let what = format!("the normalizer ({})", short_name(class));
    let mean = archive.floats(tensor(state, "_mean", &what)?, &format!("{what}._mean"))?;
    let std = archive.floats(tensor(state, "_std", &what)?, &format!("{what}._std"))?;
    let eps = match state.get("eps") {
        Some(Value::Float(e)) if e.is_finite() && *e >= 0.0 => *e as f32,
        other => {
            return Err(format!(
                "{what}.eps is {other:?}, not a float of at least 0"
            ));
        }
    };
    if mean.len() != n_in || std.len() != n_in {
        return Err(format!(
            "{what} has {} entries, the actor takes {n_in}",
            mean.len()
        ));
    }
    Ok(Some((mean, std.iter().map(|s| s + eps).collect())))
}
