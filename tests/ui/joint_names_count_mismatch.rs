// `joint_names` gives one name per row of the table: here one too few, then one too many.
calib_macros::robot! {
    pub struct TooFew;
    units: mm, deg;
    table {
        a, d, alpha, theta, range;
        0, 100, 0, 0, -170..170;
        0, 0, 90, 0, -170..170;
        400, 0, 0, 0, -170..170;
    }
    joint_names: "joint_1", "joint_2";
}

calib_macros::robot! {
    pub struct TooMany;
    units: mm, deg;
    table {
        a, d, alpha, theta, range;
        0, 100, 0, 0, -170..170;
        0, 0, 90, 0, -170..170;
    }
    joint_names: "joint_1", "joint_2", "joint_3";
}

fn main() {}
