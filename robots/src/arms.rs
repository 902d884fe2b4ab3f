//! Common arms: Universal Robots UR5e and UR10, Franka Emika Panda, KUKA LBR iiwa 14 R820.

calib_macros::robot! {
    /// Universal Robots UR5e (6 joints).
    ///
    /// Source: UR's published DH parameters for the UR5e (standard DH, m): `d1 = 0.1625`,
    /// `a2 = -0.425`, `a3 = -0.3922`, `d4 = 0.1333`, `d5 = 0.0997`, `d6 = 0.0996`,
    /// `alpha = (90, 0, 0, 90, -90, 0)` deg. The standard-DH product regroups exactly into
    /// Craig MDH rows with the same numbers (`a_{i-1}`, `alpha_{i-1}` of row `i` = DH `a`,
    /// `alpha` of joint `i - 1`), here in mm and deg.
    ///
    /// Frames as in `ur_description` (ROS 2): base frame `base_link` (which is `base_link_inertia`
    /// turned by 180 deg about z, hence `theta1 = 180` deg), tip `tool0`, no tool offset.
    /// Joint limits (deg): +-360, elbow (joint 3) +-180. Joints 2, 3, 4 are parallel: joints 3
    /// and 4 carry a Hayati beta (nominal 0).
    ///
    /// Link masses (kg) and centres of mass (mm, MDH link frame i after `T_i`), for the
    /// compliance model: UR's published values (`ur_description`'s `physical_parameters.yaml`),
    /// moved from UR's DH frames into these MDH frames.
    pub struct Ur5e;
    units: mm, deg;
    beta: hayati;
    table {
        a,      d,     alpha, theta, beta, range,     mass,  com_x,  com_y,  com_z;
        0,      162.5, 0,     180,   _,    -360..360, 3.761, 0,      -1.93,  -25.61;
        0,      0,     90,    0,     _,    -360..360, 8.058, -212.5, 0,      113.36;
        -425,   0,     0,     0,     0,    -180..180, 2.846, -242.2, 0,      26.5;
        -392.2, 133.3, 0,     0,     0,    -360..360, 1.37,  0,      -16.34, -1.8;
        0,      99.7,  90,    0,     _,    -360..360, 1.3,   0,      16.34,  -1.8;
        0,      99.6,  -90,   0,     _,    -360..360, 0.365, 0,      0,      -1.159;
    }
}

calib_macros::robot! {
    /// Universal Robots UR10 (CB3, 6 joints), the nominal model of the IPA laser-tracker data.
    ///
    /// Source: UR's published DH parameters for the UR10 (standard DH, m): `d1 = 0.1273`,
    /// `a2 = -0.612`, `a3 = -0.5723`, `d4 = 0.163941`, `d5 = 0.1157`, `d6 = 0.0922`,
    /// `alpha = (90, 0, 0, 90, -90, 0)` deg, regrouped into Craig MDH rows as for [`Ur5e`], here
    /// in mm and deg.
    ///
    /// Frames as in `ur_description` (ROS 2): base frame `base_link` (`theta1 = 180` deg), tip
    /// `tool0`, no tool offset. Joint limits (deg): +-360, elbow (joint 3) +-180. Joints 3 and 4
    /// carry a Hayati beta (nominal 0).
    ///
    /// Link masses (kg) and centres of mass (mm, MDH link frame i after `T_i`), for the
    /// compliance model: UR's published values (`ur_description`'s `physical_parameters.yaml`),
    /// moved from UR's DH frames into these MDH frames.
    pub struct Ur10;
    units: mm, deg;
    beta: hayati;
    table {
        a,      d,       alpha, theta, beta, range,     mass,  com_x,  com_y, com_z;
        0,      127.3,   0,     180,   _,    -360..360, 7.1,   21,     -27,   0;
        0,      0,       90,    0,     _,    -360..360, 12.7,  -232,   0,     158;
        -612,   0,       0,     0,     0,    -180..180, 4.27,  -332.3, 0,     68;
        -572.3, 163.941, 0,     0,     0,    -360..360, 2,     0,      -18,   7;
        0,      115.7,   90,    0,     _,    -360..360, 2,     0,      18,    -7;
        0,      92.2,    -90,   0,     _,    -360..360, 0.365, 0,      0,     -26;
    }
}

calib_macros::robot! {
    /// Franka Emika Panda, arm only (7 joints, no hand).
    ///
    /// Source: Franka's published Craig (modified DH) table (m, rad): `d1 = 0.333`,
    /// `d3 = 0.316`, `a3 = 0.0825`, `a4 = -0.0825`, `d5 = 0.384`, `a6 = 0.088`,
    /// `alpha = (0, -pi/2, pi/2, pi/2, -pi/2, pi/2, pi/2)`, and the flange `d = 0.107` along
    /// axis 7, here in mm and rad (exact pi/2). The flange offset lies on axis 7, so it is
    /// folded into `d7 = 107` and the last frame is the flange `panda_link8` itself (no tool
    /// offset); base frame `panda_link0`.
    ///
    /// Joint limits (rad), Franka's datasheet: `[-2.8973, 2.8973]`, `[-1.7628, 1.7628]`,
    /// `[-2.8973, 2.8973]`, `[-3.0718, -0.0698]`, `[-2.8973, 2.8973]`, `[-0.0175, 3.7525]`,
    /// `[-2.8973, 2.8973]`. No two consecutive axes are parallel: no beta.
    ///
    /// No link masses: the description at hand has no `<inertial>`s, so a compliance model
    /// needs a URDF that has them (`calib identify --urdf`).
    pub struct Panda;
    units: mm, rad;
    beta: hayati;
    table {
        a,     d,   alpha,               theta, range;
        0,     333, 0,                   0,     -2.8973..2.8973;
        0,     0,   -1.5707963267948966, 0,     -1.7628..1.7628;
        0,     316, 1.5707963267948966,  0,     -2.8973..2.8973;
        82.5,  0,   1.5707963267948966,  0,     -3.0718..-0.0698;
        -82.5, 384, -1.5707963267948966, 0,     -2.8973..2.8973;
        0,     0,   1.5707963267948966,  0,     -0.0175..3.7525;
        88,    107, 1.5707963267948966,  0,     -2.8973..2.8973;
    }
}

calib_macros::robot! {
    /// KUKA LBR iiwa 14 R820 (7 joints).
    ///
    /// Source: KUKA's published dimensions of the LBR iiwa 14 R820 (mm): base to axis 2
    /// `360`, axis 2 to axis 4 `420`, axis 4 to axis 6 `400`, axis 6 to the flange `126`; all
    /// link offsets `a = 0`; consecutive axes perpendicular, written as Craig MDH with
    /// `alpha = (0, -90, 90, 90, -90, -90, 90)` deg (the axis senses of the Drake/ROS
    /// description `iiwa_description`). Base frame `iiwa_link_0`, tip the flange
    /// (`iiwa_link_ee_kuka`, 126 mm beyond axis 6 on axis 7, same orientation as `iiwa_link_7`),
    /// no tool offset.
    ///
    /// Joint limits (deg), KUKA's: +-170, +-120, +-170, +-120, +-170, +-120, +-175. No beta.
    ///
    /// Link masses (kg) and centres of mass (mm, MDH link frame i after `T_i`), for the
    /// compliance model: the `<inertial>`s of Drake's `iiwa_description` (estimates; KUKA
    /// publishes none), moved into these MDH frames.
    pub struct Iiwa14;
    units: mm, deg;
    beta: hayati;
    table {
        a, d,   alpha, theta, range,     mass, com_x, com_y, com_z;
        0, 360, 0,     0,     -170..170, 5.76, 0,     -30,   -82.5;
        0, 0,   -90,   0,     -120..120, 6.35, -0.3,  -59,   42;
        0, 420, 90,    0,     -170..170, 3.5,  0,     30,    -85.5;
        0, 0,   90,    0,     -120..120, 3.5,  0,     67,    34;
        0, 400, -90,   0,     -170..170, 3.5,  -0.1,  -21,   -139.5;
        0, 0,   -90,   0,     -120..120, 1.8,  0,     -0.6,  0.4;
        0, 126, 90,    0,     -175..175, 1.2,  0,     0,     -25;
    }
}
