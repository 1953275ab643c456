//! The subset of Python's pickle that TorchScript's serializer writes into an archive's `data.pkl`
//! (protocol 2: the module tree as `NEWOBJ` + `BUILD` objects, tensors as
//! `torch._utils._rebuild_tensor_v2` calls over persistent storage ids), read into a value tree
//! without running anything (`docs/design.md`, "Checkpoint import").
//!
//! A class is never instantiated: an object is its class name and the state `BUILD` gave it, a call
//! the reader does not know is kept by name only. An opcode outside the subset is an error that
//! names it, and the work a file can make the reader do is bounded (a pickle whose memo references
//! blow up is refused, not followed).

/// A value of the pickle's tree.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// Python's `None`.
    None,
    /// A bool.
    Bool(bool),
    /// An int that fits an `i64`.
    Int(i64),
    /// A float.
    Float(f64),
    /// A str.
    Str(String),
    /// A tuple.
    Tuple(Vec<Value>),
    /// A list.
    List(Vec<Value>),
    /// A dict, in insertion order.
    Dict(Vec<(Value, Value)>),
    /// A class or function named by `GLOBAL`: `module`, `name`.
    Global(String, String),
    /// An object: its class (`module.name`) and the state `BUILD` set (a dict of attributes for a
    /// TorchScript module).
    Object(String, Box<Value>),
    /// A tensor rebuilt by `torch._utils._rebuild_tensor_v2`.
    Tensor(TensorRef),
    /// The result of a call the reader does not interpret, by the callable's name.
    Opaque(String),
    /// A persistent id (`BINPERSID`) before a tensor call consumes it.
    Persistent(Box<Value>),
}

/// A tensor as the pickle describes it: which storage, where in it, and its shape.
#[derive(Clone, Debug, PartialEq)]
pub struct TensorRef {
    /// The storage class's name (`FloatStorage`, `DoubleStorage`, ...).
    pub storage_type: String,
    /// The storage's key: its bytes are the archive's `data/<key>`.
    pub key: String,
    /// Elements in the storage.
    pub storage_len: usize,
    /// The tensor's first element in the storage.
    pub offset: usize,
    /// The tensor's shape.
    pub shape: Vec<usize>,
    /// The tensor's strides, in elements.
    pub stride: Vec<usize>,
}

impl Value {
    /// A dict's entry by string key.
    pub fn get(&self, key: &str) -> Option<&Value> {
        match self {
            Value::Dict(entries) => entries
                .iter()
                .find(|(k, _)| matches!(k, Value::Str(s) if s == key))
                .map(|(_, v)| v),
            _ => None,
        }
    }

    /// Whether the tree nests deeper than `limit` (looked at no deeper than that).
    fn deeper_than(&self, limit: usize) -> bool {
        let children: Box<dyn Iterator<Item = &Value>> = match self {
            Value::Tuple(v) | Value::List(v) => Box::new(v.iter()),
            Value::Dict(e) => Box::new(e.iter().flat_map(|(k, v)| [k, v])),
            Value::Object(_, s) | Value::Persistent(s) => Box::new(std::iter::once(s.as_ref())),
            _ => return false,
        };
        let mut children = children.peekable();
        if children.peek().is_none() {
            return false;
        }
        limit == 0 || children.any(|c| c.deeper_than(limit - 1))
    }

    /// Values in the tree, for the work budget.
    fn nodes(&self) -> usize {
        match self {
            Value::Tuple(v) | Value::List(v) => 1 + v.iter().map(Value::nodes).sum::<usize>(),
            Value::Dict(e) => 1 + e.iter().map(|(k, v)| k.nodes() + v.nodes()).sum::<usize>(),
            Value::Object(_, s) | Value::Persistent(s) => 1 + s.nodes(),
            _ => 1,
        }
    }
}

/// The most values a pickle may make, memo copies included: a policy's tree has a few hundred.
const MAX_NODES: usize = 1_000_000;
/// The deepest nesting of values a pickle may make (a policy's is under 10); deeper trees would
/// overflow the stack of the recursive walks over them.
const MAX_DEPTH: usize = 100;

/// Refuses a value nesting deeper than `limit`: one placed inside a container on the stack is checked
/// against `MAX_DEPTH - 1`, so every tree the reader builds stays within [`MAX_DEPTH`].
fn nested(v: &Value, limit: usize) -> Result<(), String> {
    if v.deeper_than(limit) {
        return Err(format!("the pickle nests values deeper than {MAX_DEPTH}"));
    }
    Ok(())
}

/// The depth a value placed inside a container may have.
const INNER: usize = MAX_DEPTH - 1;

enum Item {
    Mark,
    /// A value, and the memo key it was last stored under while on the stack: Python's pickler
    /// memoizes a container or an object before filling or building it, so the memo's copy is
    /// refreshed when the value on the stack changes.
    Value(Value, Option<u32>),
}

struct Machine<'a> {
    bytes: &'a [u8],
    at: usize,
    stack: Vec<Item>,
    memo: std::collections::HashMap<u32, Value>,
    nodes: usize,
}

/// Reads the pickle `bytes` into its value tree.
pub fn read(bytes: &[u8]) -> Result<Value, String> {
    Machine {
        bytes,
        at: 0,
        stack: Vec::new(),
        memo: std::collections::HashMap::new(),
        nodes: 0,
    }
    .run()
}

impl Machine<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], String> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.bytes.len())
            .ok_or_else(|| format!("the pickle ends inside an argument at byte {}", self.at))?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }

    fn u16(&mut self) -> Result<u16, String> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self) -> Result<u32, String> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn line(&mut self) -> Result<String, String> {
        let rest = &self.bytes[self.at..];
        let n = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or("a GLOBAL without its newline")?;
        let s = String::from_utf8(rest[..n].to_vec()).map_err(|e| e.to_string())?;
        self.at += n + 1;
        Ok(s)
    }

    fn text(&mut self, n: usize) -> Result<Value, String> {
        let b = self.take(n)?.to_vec();
        String::from_utf8(b)
            .map(Value::Str)
            .map_err(|e| format!("a string that is not UTF-8: {e}"))
    }

    fn push(&mut self, v: Value) -> Result<(), String> {
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return Err(format!("the pickle makes more than {MAX_NODES} values"));
        }
        nested(&v, MAX_DEPTH)?;
        self.stack.push(Item::Value(v, None));
        Ok(())
    }

    fn pop(&mut self) -> Result<Value, String> {
        match self.stack.pop() {
            Some(Item::Value(v, _)) => Ok(v),
            Some(Item::Mark) => Err("a MARK where a value was expected".into()),
            None => Err("the pickle pops an empty stack".into()),
        }
    }

    /// The values above the topmost mark, which is removed.
    fn pop_mark(&mut self) -> Result<Vec<Value>, String> {
        let mut out = Vec::new();
        loop {
            match self.stack.pop() {
                Some(Item::Value(v, _)) => out.push(v),
                Some(Item::Mark) => break,
                None => return Err("no MARK to pop to".into()),
            }
        }
        out.reverse();
        Ok(out)
    }

    fn top(&mut self) -> Result<&mut Value, String> {
        match self.stack.last_mut() {
            Some(Item::Value(v, _)) => Ok(v),
            _ => Err("no value on the stack to add to".into()),
        }
    }

    fn memo_put(&mut self, key: u32) -> Result<(), String> {
        let v = match self.stack.last_mut() {
            Some(Item::Value(v, k)) => {
                *k = Some(key);
                v.clone()
            }
            _ => return Err("a memo put without a value".into()),
        };
        self.memo.insert(key, v);
        Ok(())
    }

    /// After the value on top changed in place (filled, built): its memo copy, if it has one, anew.
    fn refresh_memo(&mut self) -> Result<(), String> {
        if let Some(Item::Value(v, Some(key))) = self.stack.last() {
            let (v, key) = (v.clone(), *key);
            self.nodes += v.nodes();
            if self.nodes > MAX_NODES {
                return Err(format!("the pickle makes more than {MAX_NODES} values"));
            }
            self.memo.insert(key, v);
        }
        Ok(())
    }

    fn memo_get(&mut self, key: u32) -> Result<(), String> {
        let v = self
            .memo
            .get(&key)
            .cloned()
            .ok_or_else(|| format!("memo entry {key} read before it was written"))?;
        self.nodes += v.nodes();
        self.push(v)
    }

    fn run(mut self) -> Result<Value, String> {
        loop {
            let op = self.u8()?;
            match op {
                0x80 => {
                    let _protocol = self.u8()?;
                }
                0x95 => {
                    let _frame = self.take(8)?;
                }
                b'.' => return self.pop(),
                b'(' => self.stack.push(Item::Mark),
                b'N' => self.push(Value::None)?,
                0x88 => self.push(Value::Bool(true))?,
                0x89 => self.push(Value::Bool(false))?,
                b'K' => {
                    let v = self.u8()?;
                    self.push(Value::Int(i64::from(v)))?;
                }
                b'M' => {
                    let v = self.u16()?;
                    self.push(Value::Int(i64::from(v)))?;
                }
                b'J' => {
                    let v = self.u32()? as i32;
                    self.push(Value::Int(i64::from(v)))?;
                }
                0x8a => {
                    let n = usize::from(self.u8()?);
                    let b = self.take(n)?;
                    if n > 8 {
                        return Err(format!("an int of {n} bytes"));
                    }
                    let mut v: i64 = 0;
                    for (i, &byte) in b.iter().enumerate() {
                        v |= i64::from(byte) << (8 * i);
                    }
                    if n > 0 && n < 8 && b[n - 1] & 0x80 != 0 {
                        v -= 1i64 << (8 * n);
                    }
                    self.push(Value::Int(v))?;
                }
                b'G' => {
                    let b = self.take(8)?;
                    let v = f64::from_be_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]);
                    self.push(Value::Float(v))?;
                }
                b'X' => {
                    let n = self.u32()? as usize;
                    let v = self.text(n)?;
                    self.push(v)?;
                }
                0x8c => {
                    let n = usize::from(self.u8()?);
                    let v = self.text(n)?;
                    self.push(v)?;
                }
                b'c' => {
                    let module = self.line()?;
                    let name = self.line()?;
                    self.push(Value::Global(module, name))?;
                }
                0x93 => {
                    let name = self.pop()?;
                    let module = self.pop()?;
                    let (Value::Str(module), Value::Str(name)) = (module, name) else {
                        return Err("STACK_GLOBAL of values that are not strings".into());
                    };
                    self.push(Value::Global(module, name))?;
                }
                b'q' => {
                    let k = self.u8()?;
                    self.memo_put(u32::from(k))?;
                }
                b'r' => {
                    let k = self.u32()?;
                    self.memo_put(k)?;
                }
                0x94 => {
                    let k = u32::try_from(self.memo.len()).map_err(|e| e.to_string())?;
                    self.memo_put(k)?;
                }
                b'h' => {
                    let k = self.u8()?;
                    self.memo_get(u32::from(k))?;
                }
                b'j' => {
                    let k = self.u32()?;
                    self.memo_get(k)?;
                }
                b')' => self.push(Value::Tuple(Vec::new()))?,
                b't' => {
                    let items = self.pop_mark()?;
                    self.push(Value::Tuple(items))?;
                }
                0x85..=0x87 => {
                    let n = usize::from(op - 0x84);
                    let mut items = Vec::with_capacity(n);
                    for _ in 0..n {
                        items.push(self.pop()?);
                    }
                    items.reverse();
                    self.push(Value::Tuple(items))?;
                }
                b']' => self.push(Value::List(Vec::new()))?,
                b'}' => self.push(Value::Dict(Vec::new()))?,
                b'a' => {
                    let v = self.pop()?;
                    nested(&v, INNER)?;
                    match self.top()? {
                        Value::List(items) => items.push(v),
                        _ => return Err("APPEND to a value that is not a list".into()),
                    }
                    self.refresh_memo()?;
                }
                b'e' => {
                    let vs = self.pop_mark()?;
                    vs.iter().try_for_each(|v| nested(v, INNER))?;
                    match self.top()? {
                        Value::List(items) => items.extend(vs),
                        _ => return Err("APPENDS to a value that is not a list".into()),
                    }
                    self.refresh_memo()?;
                }
                b's' => {
                    let v = self.pop()?;
                    let k = self.pop()?;
                    nested(&k, INNER)?;
                    nested(&v, INNER)?;
                    match self.top()? {
                        Value::Dict(entries) => entries.push((k, v)),
                        _ => return Err("SETITEM on a value that is not a dict".into()),
                    }
                    self.refresh_memo()?;
                }
                b'u' => {
                    let kvs = self.pop_mark()?;
                    kvs.iter().try_for_each(|v| nested(v, INNER))?;
                    if kvs.len() % 2 != 0 {
                        return Err("SETITEMS with an odd number of values".into());
                    }
                    let mut it = kvs.into_iter();
                    let mut pairs = Vec::new();
                    while let (Some(k), Some(v)) = (it.next(), it.next()) {
                        pairs.push((k, v));
                    }
                    match self.top()? {
                        Value::Dict(entries) => entries.extend(pairs),
                        _ => return Err("SETITEMS on a value that is not a dict".into()),
                    }
                    self.refresh_memo()?;
                }
                0x81 => {
                    let _args = self.pop()?;
                    let class = match self.pop()? {
                        Value::Global(m, n) => format!("{m}.{n}"),
                        other => return Err(format!("NEWOBJ of {other:?}, not a class")),
                    };
                    self.push(Value::Object(class, Box::new(Value::None)))?;
                }
                b'b' => {
                    let state = self.pop()?;
                    nested(&state, INNER)?;
                    match self.top()? {
                        Value::Object(_, s) => **s = state,
                        Value::Dict(entries) => match state {
                            Value::Dict(more) => entries.extend(more),
                            _ => return Err("BUILD of a dict with a state that is not one".into()),
                        },
                        _ => return Err("BUILD of a value that is not an object".into()),
                    }
                    self.refresh_memo()?;
                }
                b'Q' => {
                    let id = self.pop()?;
                    self.push(Value::Persistent(Box::new(id)))?;
                }
                b'R' => {
                    let args = self.pop()?;
                    let callable = self.pop()?;
                    let v = reduce(callable, args)?;
                    self.push(v)?;
                }
                other => {
                    return Err(format!(
                        "pickle opcode 0x{other:02x} at byte {} is not one TorchScript writes",
                        self.at - 1
                    ));
                }
            }
        }
    }
}

fn int(v: &Value, what: &str) -> Result<usize, String> {
    match v {
        Value::Int(i) => usize::try_from(*i).map_err(|_| format!("{what} {i} is negative")),
        other => Err(format!("{what} is {other:?}, not an int")),
    }
}

fn ints(v: &Value, what: &str) -> Result<Vec<usize>, String> {
    match v {
        Value::Tuple(items) | Value::List(items) => items.iter().map(|i| int(i, what)).collect(),
        other => Err(format!("{what} is {other:?}, not a tuple")),
    }
}

/// A call: the tensor rebuild, an empty `OrderedDict`, TorchScript's list builders; anything else is
/// kept as its name.
fn reduce(callable: Value, args: Value) -> Result<Value, String> {
    let Value::Global(module, name) = &callable else {
        return Err(format!("REDUCE of {callable:?}, not a global"));
    };
    match (module.as_str(), name.as_str()) {
        ("torch._utils", "_rebuild_tensor_v2") => {
            let Value::Tuple(a) = args else {
                return Err("_rebuild_tensor_v2 without an argument tuple".into());
            };
            let (Some(Value::Persistent(id)), Some(offset), Some(shape), Some(stride)) =
                (a.first(), a.get(1), a.get(2), a.get(3))
            else {
                return Err("_rebuild_tensor_v2 without (storage, offset, size, stride)".into());
            };
            let Value::Tuple(id) = id.as_ref() else {
                return Err("a storage id that is not a tuple".into());
            };
            let (Some(Value::Str(tag)), Some(Value::Global(_, storage_type)), Some(key), Some(len)) =
                (id.first(), id.get(1), id.get(2), id.get(4))
            else {
                return Err(format!(
                    "a storage id {id:?} unlike ('storage', type, key, device, numel)"
                ));
            };
            if tag != "storage" {
                return Err(format!("a persistent id tagged {tag:?}, not 'storage'"));
            }
            let key = match key {
                Value::Str(s) => s.clone(),
                other => return Err(format!("a storage key {other:?}, not a string")),
            };
            Ok(Value::Tensor(TensorRef {
                storage_type: storage_type.clone(),
                key,
                storage_len: int(len, "a storage's size")?,
                offset: int(offset, "a tensor's offset")?,
                shape: ints(shape, "a tensor's size")?,
                stride: ints(stride, "a tensor's stride")?,
            }))
        }
        ("collections", "OrderedDict") => Ok(Value::Dict(Vec::new())),
        ("torch.jit._pickle", n) if n.starts_with("build_") => match args {
            Value::Tuple(mut a) if a.len() == 1 => Ok(a.remove(0)),
            _ => Err(format!("{n} without its one argument")),
        },
        _ => Ok(Value::Opaque(format!("{module}.{name}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_module_tree_reads_as_objects_with_their_attributes() {
        // GLOBAL 'm Lin', EMPTY_TUPLE, NEWOBJ, EMPTY_DICT, MARK, 'w' 3, 'f' 1.5, True, SETITEMS,
        // BUILD, STOP: an object with three attributes.
        let mut p = vec![0x80, 2];
        p.extend(b"cm\nLin\n)\x81}(");
        p.extend(b"\x8c\x01wK\x03");
        p.extend(b"\x8c\x01fG");
        p.extend(1.5f64.to_be_bytes());
        p.extend(b"\x8c\x01t\x88ub.");
        let v = read(&p).unwrap();
        let Value::Object(class, state) = v else {
            panic!("{v:?}")
        };
        assert_eq!(class, "m.Lin");
        assert_eq!(state.get("w"), Some(&Value::Int(3)));
        assert_eq!(state.get("f"), Some(&Value::Float(1.5)));
        assert_eq!(state.get("t"), Some(&Value::Bool(true)));
    }

    #[test]
    fn an_object_memoized_before_its_build_reads_back_built() {
        // Python's order: GLOBAL, EMPTY_TUPLE, NEWOBJ, BINPUT 0, then the state and BUILD; a
        // tuple of the object and its memo reference holds it built twice.
        let mut p = vec![0x80, 2];
        p.extend(b"cm\nLin\n)\x81q\x00}(\x8c\x01wK\x03ub");
        p.extend(b"h\x00\x86.");
        let Value::Tuple(items) = read(&p).unwrap() else {
            panic!("a tuple")
        };
        assert_eq!(items[0], items[1]);
        let Value::Object(_, state) = &items[1] else {
            panic!("{items:?}")
        };
        assert_eq!(state.get("w"), Some(&Value::Int(3)));
    }

    #[test]
    fn negative_ints_and_memo_references_read_back() {
        // BININT -2, BINPUT 0, POP-free: a tuple of the int and its memo copy; LONG1 -1.
        let mut p = vec![0x80, 2, b'J'];
        p.extend((-2i32).to_le_bytes());
        p.extend(b"q\x00h\x00\x8a\x01\xff\x87.");
        assert_eq!(
            read(&p).unwrap(),
            Value::Tuple(vec![Value::Int(-2), Value::Int(-2), Value::Int(-1)])
        );
    }

    #[test]
    fn broken_pickles_are_errors_not_panics() {
        for bad in [
            &b""[..],
            b"\x80\x02",
            b"h\x05.",
            b"t.",
            b"(u.",
            b"X\xff\xff\xff\xff",
            b"\x80\x02}K\x01a.",
            b"\x80\x02K\x01K\x02\x81.",
            b"\xfe",
        ] {
            assert!(read(bad).is_err(), "{bad:?}");
        }
    }

    #[test]
    fn random_and_mutated_pickles_never_panic() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // A real module tree (the fixture exporter's), then mutated: flipped bytes, cut short.
        let archive = std::fs::File::open(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fixtures/rsl_rl/walking_tiny_jit.pt"
        ))
        .unwrap();
        let mut zip = zip::ZipArchive::new(archive).unwrap();
        let mut pkl = Vec::new();
        std::io::Read::read_to_end(
            &mut zip.by_name("walking_tiny_jit/data.pkl").unwrap(),
            &mut pkl,
        )
        .unwrap();
        assert!(matches!(read(&pkl), Ok(Value::Object(..))));
        for _ in 0..3000 {
            let mut bad = pkl.clone();
            for _ in 0..rng.random_range(1..4) {
                let i = rng.random_range(0..bad.len());
                bad[i] = rng.random();
            }
            bad.truncate(rng.random_range(1..=bad.len()));
            let _ = read(&bad);
        }
        for _ in 0..3000 {
            let n = rng.random_range(0..64);
            let bytes: Vec<u8> = (0..n).map(|_| rng.random()).collect();
            let _ = read(&bytes);
        }
    }

    #[test]
    fn a_deep_nesting_is_refused() {
        // An int wrapped in a million one-tuples; and lists appended into each other.
        let mut p = vec![0x80, 2, b'K', 1];
        p.extend(std::iter::repeat_n(0x85, 1_000_000));
        p.push(b'.');
        let e = read(&p).unwrap_err();
        assert!(e.contains("deeper than"), "{e}");
        let mut p = vec![0x80, 2];
        p.extend(std::iter::repeat_n(b']', 1000));
        p.extend(std::iter::repeat_n(b'a', 999));
        p.push(b'.');
        let e = read(&p).unwrap_err();
        assert!(e.contains("deeper than"), "{e}");
    }

    #[test]
    fn a_memo_bomb_is_refused() {
        // A list, then 30 times: a list of the list twice (2^30 values once copied out).
        let mut p = vec![0x80, 2, b']', b'q', 0];
        for _ in 0..30 {
            p.extend(b"(h\x00h\x00lq\x00");
        }
        p.push(b'.');
        // `l` (LIST) is not in TorchScript's subset, so build the pairs as tuples instead.
        let p: Vec<u8> = p
            .iter()
            .map(|&b| if b == b'l' { b't' } else { b })
            .collect();
        let e = read(&p).unwrap_err();
        assert!(e.contains("more than"), "{e}");
    }
}
