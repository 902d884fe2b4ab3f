// A tip link the URDF does not have: the error points at the link name and lists the links.
// The path is relative to the test crate trybuild generates in target/tests/trybuild/.
calib_macros::robot! {
    pub struct Arm;
    urdf: "../../../../robots/urdf/jaka_zu18_paper.urdf";
    tip_link: "gripper";
}

fn main() {}
