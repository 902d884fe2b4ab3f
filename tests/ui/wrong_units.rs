// Centimetres and gradians are not units the macro knows.
calib_macros::robot! {
    pub struct Arm;
    units: cm, grad;
    table {
        a, d, alpha, theta, range;
        0, 100, 0, 0, -170..170;
    }
}

fn main() {}
