// A URDF path that does not exist (paths are relative to the crate's Cargo.toml).
calib_macros::robot! {
    pub struct Arm;
    urdf: "no/such/robot.urdf";
}

fn main() {}
