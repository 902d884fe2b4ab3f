// Mass columns: a negative mass, a row with some of its four mass cells `_`, and a header
// with only some of the four columns.
calib_macros::robot! {
    pub struct NegativeMass;
    units: mm, deg;
    table {
        a, d,   alpha, theta, range,     mass, com_x, com_y, com_z;
        0, 100, 0,     0,     -180..180, -2,   0,     0,     10;
        0, 0,   90,    0,     -180..180, 3,    _,     0,     20;
        0, 0,   0,     0,     -180..180, _,    _,     _,     _;
    }
}

calib_macros::robot! {
    pub struct PartialMassColumns;
    units: mm, deg;
    table {
        a, d,   alpha, theta, range,     mass, com_x;
        0, 100, 0,     0,     -180..180, 2,    0;
    }
}

fn main() {}
