//! The offline motion-capture tools, apart from the core (characters, clips, poses,
//! kinematics): BVH reading ([`bvh`]) and writing ([`bvh_write`]), retargeting a BVH take
//! onto a character ([`retarget`]), closing a cycle cut from a take ([`loop_close`]), clip
//! inspection ([`inspect`]) and the repair of a hop whose cycle is incomplete
//! ([`hop_repair`], which keeps its flight's angular momentum with [`flight_momentum`] and
//! bends the legs of its stance with [`leg_ik`]). The trainer's `import-bvh`, `export`,
//! `inspect-motion` and `repair-motion` commands use them; training and the viewer need
//! only the core.

pub mod bvh;
pub mod bvh_write;
pub mod flight_momentum;
pub mod hop_repair;
pub mod inspect;
pub mod leg_ik;
pub mod loop_close;
pub mod retarget;
