//! The policy file: a checked header carrying the contract, the parameters, and a CRC-32 trailer.
//!
//! # Layout (all integers little-endian)
//! ```text
//! offset        size        field
//! 0             4           magic b"TQWP"
//! 4             2           format version (FORMAT_VERSION)
//! 6             2           header length H
//! 8             H           postcard(PolicyHeader)
//! 8 + H         P           zero padding so that the parameters start at a multiple of 4
//! 8 + H + P     4 N         N parameters, f32 little-endian: [normaliser mean, normaliser std,]
//!                           then per layer its weights (32-output panels, see `policy::Mlp`'s
//!                           module docs and `pack_linear`) and its biases
//! end - 4       4           CRC-32 (IEEE 802.3) of every byte before it
//! ```
//! The 4-byte alignment lets a firmware view the parameters in flash as `&[f32]` without copying.
//!
//! # Contract
//! [`PolicyFile::parse`] never panics. It returns `Ok` only if the file is complete, intact (CRC),
//! of this format version, made for this layout (version and hash), of a network shape this
//! controller compiles, with the action mapping constants this controller applies, and with finite
//! parameters and a positive normaliser scale.

use core::fmt;

use crate::layout::{
    ActionKind, INTERMEDIATE_POSE_RAD, LAYOUT_HASH, LAYOUT_VERSION, NUM_JOINTS,
    STUDENT_POSITION_SCALE, WALKING_ACTION_SCALE, WALKING_POSE_RAD, WHEEL_SPEED_SCALE_RAD_S,
    WHEELED_ACTION_SCALE, WHEELED_POSE_RAD, WHEELED_STEERING_SCALE,
};

/// First four bytes of every policy file.
pub const MAGIC: [u8; 4] = *b"TQWP";
/// The one format version this controller reads.
pub const FORMAT_VERSION: u16 = 2;
/// Hidden sizes of the student network (paper Tables 1-2 and REFERENCE 7.2: 512-256-128).
pub const STUDENT_HIDDEN: [u16; 3] = [512, 256, 128];
/// Hidden sizes of the teacher networks (REFERENCE 7.1: the distilled gen-2 teachers are 128-128-128).
pub const TEACHER_HIDDEN: [u16; 3] = [128, 128, 128];

pub(crate) const PREFIX_LEN: usize = 8;
pub(crate) const CRC_LEN: usize = 4;
pub(crate) const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
/// Upper bound of an encoded header; a longer header length field is malformed.
pub(crate) const MAX_HEADER_LEN: usize = 512;

/// Layer sizes of a four-layer MLP.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct NetworkShape {
    /// Observation size.
    pub input: u16,
    /// Hidden layer sizes.
    pub hidden: [u16; 3],
    /// Action size.
    pub output: u16,
}

impl NetworkShape {
    /// The shape this controller compiles for `kind`.
    pub const fn for_kind(kind: ActionKind) -> Self {
        let hidden = match kind {
            ActionKind::Student => STUDENT_HIDDEN,
            ActionKind::Walking | ActionKind::Wheeled => TEACHER_HIDDEN,
        };
        NetworkShape {
            input: kind.obs_dim() as u16,
            hidden,
            output: kind.action_dim() as u16,
        }
    }

    /// Layer sizes `[input, hidden 1, hidden 2, hidden 3, output]`.
    pub const fn dims(&self) -> [usize; 5] {
        [
            self.input as usize,
            self.hidden[0] as usize,
            self.hidden[1] as usize,
            self.hidden[2] as usize,
            self.output as usize,
        ]
    }

    /// Parameters of the four layers (weights and biases).
    pub const fn layer_params(&self) -> usize {
        let s = self.dims();
        s[1] * (s[0] + 1) + s[2] * (s[1] + 1) + s[3] * (s[2] + 1) + s[4] * (s[3] + 1)
    }
}

/// The contract a policy file carries.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolicyHeader {
    /// [`LAYOUT_VERSION`] the policy was trained against.
    pub layout_version: u16,
    /// [`LAYOUT_HASH`] the policy was trained against.
    pub layout_hash: u32,
    /// Which observation layout and action mapping the policy uses.
    pub action_kind: ActionKind,
    /// Network shape.
    pub shape: NetworkShape,
    /// Scale of the position actions (target = scale a + offset).
    pub position_scale: f32,
    /// Scale of the steering (upper2) actions, rad per unit: [`WHEELED_STEERING_SCALE`] for the
    /// wheeled teacher, equal to `position_scale` for the others.
    pub steering_scale: f32,
    /// Wheel velocity per unit of raw wheel action, rad/s.
    pub wheel_speed_scale_rad_s: f32,
    /// Offsets added to the scaled position actions, rad, per joint (wheels 0).
    pub offsets_rad: [f32; NUM_JOINTS],
    /// Pose the joint-position observation is relative to, rad, per joint (wheels 0).
    pub default_pose_rad: [f32; NUM_JOINTS],
    /// Whether the parameters start with an observation normaliser (mean, then std, `input` each).
    pub normaliser: bool,
}

impl PolicyHeader {
    /// The header this controller expects for a `kind` policy.
    pub const fn for_kind(kind: ActionKind, normaliser: bool) -> Self {
        let steering_scale = match kind {
            ActionKind::Wheeled => WHEELED_STEERING_SCALE,
            ActionKind::Walking => WALKING_ACTION_SCALE,
            ActionKind::Student => STUDENT_POSITION_SCALE,
        };
        let (position_scale, offsets_rad, default_pose_rad) = match kind {
            ActionKind::Walking => (WALKING_ACTION_SCALE, WALKING_POSE_RAD, WALKING_POSE_RAD),
            ActionKind::Wheeled => (WHEELED_ACTION_SCALE, WHEELED_POSE_RAD, WHEELED_POSE_RAD),
            ActionKind::Student => (
                STUDENT_POSITION_SCALE,
                [0.0; NUM_JOINTS],
                INTERMEDIATE_POSE_RAD,
            ),
        };
        PolicyHeader {
            layout_version: LAYOUT_VERSION,
            layout_hash: LAYOUT_HASH,
            action_kind: kind,
            shape: NetworkShape::for_kind(kind),
            position_scale,
            steering_scale,
            wheel_speed_scale_rad_s: WHEEL_SPEED_SCALE_RAD_S,
            offsets_rad,
            default_pose_rad,
            normaliser,
        }
    }

    /// Number of f32 parameters the file holds after the header.
    pub const fn param_count(&self) -> usize {
        let norm = if self.normaliser {
            2 * self.shape.input as usize
        } else {
            0
        };
        norm + self.shape.layer_params()
    }

    /// Checks the header against this controller's layout, shapes and action-mapping constants.
    pub fn check_contract(&self) -> Result<(), PolicyError> {
        if self.layout_version != LAYOUT_VERSION || self.layout_hash != LAYOUT_HASH {
            return Err(PolicyError::LayoutMismatch);
        }
        if self.shape != NetworkShape::for_kind(self.action_kind) {
            return Err(PolicyError::ShapeMismatch);
        }
        let want = Self::for_kind(self.action_kind, self.normaliser);
        let same_bits =
            |a: &[f32], b: &[f32]| a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
        if !same_bits(
            &[
                self.position_scale,
                self.steering_scale,
                self.wheel_speed_scale_rad_s,
            ],
            &[
                want.position_scale,
                want.steering_scale,
                want.wheel_speed_scale_rad_s,
            ],
        ) || !same_bits(&self.offsets_rad, &want.offsets_rad)
            || !same_bits(&self.default_pose_rad, &want.default_pose_rad)
        {
            return Err(PolicyError::ContractMismatch);
        }
        Ok(())
    }
}

/// Why a policy file was rejected (or could not be written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PolicyError {
    /// The bytes end before the file does.
    Truncated,
    /// The first four bytes are not [`MAGIC`].
    BadMagic,
    /// A format version this controller does not read.
    UnsupportedVersion(u16),
    /// The header does not decode.
    MalformedHeader,
    /// Bytes after the CRC trailer.
    TrailingBytes,
    /// The CRC-32 trailer does not match.
    BadChecksum,
    /// Made for another layout version or hash.
    LayoutMismatch,
    /// A network shape this controller does not compile for the file's action kind.
    ShapeMismatch,
    /// Action scales, offsets or default pose differ from this controller's constants.
    ContractMismatch,
    /// A NaN or infinite parameter.
    NonFiniteParams,
    /// A normaliser standard deviation that is not positive.
    InvalidNormaliser,
    /// A caller's buffer is too small (reading parameters, writing a file).
    BufferTooSmall,
    /// The parameter slice given to [`super::Policy::new`] is not this file's parameters.
    ParamsMismatch,
    /// An int8 file's quantisation breaks its rules: a negative weight scale, a weight of -128, or
    /// a non-zero weight of a padded input ([`super::int8::Int8PolicyFile`]).
    InvalidQuantisation,
}

impl fmt::Display for PolicyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PolicyError::Truncated => f.write_str("policy file truncated"),
            PolicyError::BadMagic => f.write_str("not a policy file (bad magic)"),
            PolicyError::UnsupportedVersion(v) => {
                write!(f, "unsupported policy format version {v}")
            }
            PolicyError::MalformedHeader => f.write_str("malformed policy header"),
            PolicyError::TrailingBytes => f.write_str("trailing bytes after policy file"),
            PolicyError::BadChecksum => f.write_str("policy file checksum mismatch"),
            PolicyError::LayoutMismatch => f.write_str("policy made for another layout"),
            PolicyError::ShapeMismatch => {
                f.write_str("policy network shape does not match the compiled network")
            }
            PolicyError::ContractMismatch => {
                f.write_str("policy action scales, offsets or default pose differ")
            }
            PolicyError::NonFiniteParams => f.write_str("policy holds non-finite parameters"),
            PolicyError::InvalidNormaliser => {
                f.write_str("policy normaliser has a non-positive std")
            }
            PolicyError::BufferTooSmall => f.write_str("buffer too small"),
            PolicyError::ParamsMismatch => {
                f.write_str("parameters do not belong to this policy file")
            }
            PolicyError::InvalidQuantisation => f.write_str(
                "int8 policy has a negative weight scale, a weight of -128 or padding that is not zero",
            ),
        }
    }
}

impl core::error::Error for PolicyError {}

/// Padding after a header of `header_len` bytes so that the parameters start 4-aligned.
pub(crate) const fn padding(header_len: usize) -> usize {
    (4 - (PREFIX_LEN + header_len) % 4) % 4
}

/// A policy file that passed every check of the module docs, borrowing its bytes.
#[derive(Clone, Copy, Debug)]
pub struct PolicyFile<'a> {
    header: PolicyHeader,
    params_le: &'a [u8],
    checksum: u32,
}

/// A policy file's frame, checked: the magic, the version, the header decoded, exactly the
/// parameters' bytes the header announces, the CRC. Shared by the f32 and the int8 files.
pub(crate) struct Frame<'a> {
    pub(crate) header: PolicyHeader,
    pub(crate) params: &'a [u8],
    pub(crate) checksum: u32,
}

/// Checks the frame of `bytes` for a file of `magic` and `version` whose parameters take
/// `params_len(header)` bytes (`None`: a shape whose size overflows).
pub(crate) fn parse_frame<'a>(
    bytes: &'a [u8],
    magic: [u8; 4],
    version: u16,
    params_len: impl Fn(&PolicyHeader) -> Option<usize>,
) -> Result<Frame<'a>, PolicyError> {
    let Some((prefix, rest)) = bytes.split_first_chunk::<PREFIX_LEN>() else {
        return Err(if bytes.get(..4).is_some_and(|m| m != magic) {
            PolicyError::BadMagic
        } else {
            PolicyError::Truncated
        });
    };
    if prefix[..4] != magic {
        return Err(PolicyError::BadMagic);
    }
    let found = u16::from_le_bytes([prefix[4], prefix[5]]);
    if found != version {
        return Err(PolicyError::UnsupportedVersion(found));
    }
    let header_len = u16::from_le_bytes([prefix[6], prefix[7]]) as usize;
    if header_len > MAX_HEADER_LEN {
        return Err(PolicyError::MalformedHeader);
    }
    let header_bytes = rest.get(..header_len).ok_or(PolicyError::Truncated)?;
    let header: PolicyHeader = match postcard::take_from_bytes(header_bytes) {
        Ok((h, [])) => h,
        _ => return Err(PolicyError::MalformedHeader),
    };
    let params_start = PREFIX_LEN + header_len + padding(header_len);
    // Checked maths: a hostile shape (u16 sizes) can overflow usize on a 32-bit target.
    let params_bytes = params_len(&header).ok_or(PolicyError::ShapeMismatch)?;
    let end = params_start
        .checked_add(params_bytes)
        .ok_or(PolicyError::ShapeMismatch)?;
    let total = end.checked_add(CRC_LEN).ok_or(PolicyError::ShapeMismatch)?;
    if bytes.len() < total {
        return Err(PolicyError::Truncated);
    }
    if bytes.len() > total {
        return Err(PolicyError::TrailingBytes);
    }
    let (Some(body), Some(stored), Some(params)) = (
        bytes.get(..end),
        bytes
            .get(end..total)
            .and_then(|b| <[u8; 4]>::try_from(b).ok()),
        bytes.get(params_start..end),
    ) else {
        return Err(PolicyError::Truncated);
    };
    let checksum = u32::from_le_bytes(stored);
    if CRC.checksum(body) != checksum {
        return Err(PolicyError::BadChecksum);
    }
    Ok(Frame {
        header,
        params,
        checksum,
    })
}

impl<'a> PolicyFile<'a> {
    /// Parses and checks `bytes` (see the module docs for the order of checks and their errors).
    pub fn parse(bytes: &'a [u8]) -> Result<Self, PolicyError> {
        let Frame {
            header,
            params: params_le,
            checksum: stored,
        } = parse_frame(bytes, MAGIC, FORMAT_VERSION, layer_bytes)?;
        header.check_contract()?;
        if !le_floats(params_le).all(f32::is_finite) {
            return Err(PolicyError::NonFiniteParams);
        }
        if header.normaliser {
            let n = header.shape.input as usize;
            let Some(std) = params_le.get(4 * n..8 * n) else {
                return Err(PolicyError::Truncated);
            };
            if le_floats(std).any(|s| s <= 0.0) {
                return Err(PolicyError::InvalidNormaliser);
            }
        }
        Ok(Self {
            header,
            params_le,
            checksum: stored,
        })
    }

    /// The file's stored CRC-32 (of every byte before it): what identifies one policy file against
    /// another, as the HIL bench checks that the firmware embeds the host's policy. A CRC-32 over
    /// the whole file would not do: over a message followed by its own CRC it is the same residue,
    /// 0x2144DF1C, for every valid file.
    pub fn checksum(&self) -> u32 {
        self.checksum
    }

    /// The checked header.
    pub fn header(&self) -> &PolicyHeader {
        &self.header
    }

    /// The parameters as little-endian bytes, 4-aligned relative to the start of the file.
    pub fn params_le_bytes(&self) -> &'a [u8] {
        self.params_le
    }

    /// Number of f32 parameters.
    pub fn param_count(&self) -> usize {
        self.params_le.len() / 4
    }

    /// Copies the parameters into `out` (at least [`Self::param_count`] long) and returns the filled
    /// prefix.
    pub fn read_params<'o>(&self, out: &'o mut [f32]) -> Result<&'o [f32], PolicyError> {
        let out = out
            .get_mut(..self.param_count())
            .ok_or(PolicyError::BufferTooSmall)?;
        for (o, p) in out.iter_mut().zip(le_floats(self.params_le)) {
            *o = p;
        }
        Ok(out)
    }

    /// `true` if `params` holds exactly this file's parameters, bit for bit.
    pub fn params_match(&self, params: &[f32]) -> bool {
        params.len() == self.param_count()
            && params
                .iter()
                .zip(le_floats(self.params_le))
                .all(|(p, q)| p.to_bits() == q.to_bits())
    }
}

/// The little-endian f32s in `bytes`, four bytes each (a trailing partial one is dropped; a file's
/// parameter block is checked to be whole before this runs).
fn le_floats(bytes: &[u8]) -> impl Iterator<Item = f32> + '_ {
    bytes
        .chunks_exact(4)
        .filter_map(|c| <[u8; 4]>::try_from(c).ok())
        .map(f32::from_le_bytes)
}

fn layer_bytes(header: &PolicyHeader) -> Option<usize> {
    let dims = header.shape.dims();
    let mut n: usize = if header.normaliser {
        dims[0].checked_mul(2)?
    } else {
        0
    };
    for w in dims.windows(2) {
        let &[inputs, outputs] = w else { return None };
        n = n.checked_add(outputs.checked_mul(inputs.checked_add(1)?)?)?;
    }
    n.checked_mul(4)
}
