// The `range` column is required: joint limits are part of the model.
calib_macros::robot! {
    pub struct Arm;
    units: mm, deg;
    table {
        a, d, alpha, theta;
        0, 100, 0, 0;
    }
}

fn main() {}
