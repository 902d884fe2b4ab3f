// A URDF with its lengths in millimetres (URDF means metres): 142.65 m is beyond the 20 m bound.
// The path is relative to the test crate trybuild generates in target/tests/trybuild/.
calib_macros::robot! {
    pub struct Arm;
    urdf: "../../../../tests/fixtures/arm_in_millimetres.urdf";
}

fn main() {}
