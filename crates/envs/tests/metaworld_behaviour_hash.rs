//! Golden hashes of the Meta-World tasks' behaviour: for every task, seeded resets and
//! seeded random actions, hashing the observations, rewards, success flags and every other
//! reported value (reward terms, instability, step count, object joint, TCP, mocap, the
//! episode's fixed quantities); and the reward functions on seeded random states. Each
//! float enters the hash with 12 significant digits, so a last-bit libm difference does not
//! change it. A change of any task's behaviour changes its hash.

use envs::Env;
use envs::tasks::metaworld::families::{
    assembly::NutReadings, pegs::PegReadings, sticks::StickReadings,
};
use envs::tasks::metaworld::family::JointReading;
use envs::tasks::metaworld::{
    ACT_DIM, EXTRA_DIM, MetaWorld, MetaWorldConfig, MetaWorldTask, MwEpisode, MwEval, MwState,
    OBS_DIM, tasks,
};

/// Seeds of the episodes per task.
const SEEDS: [u64; 3] = [0, 17, 4242];
/// Steps per episode (the random actions rarely finish a task earlier).
const STEPS: usize = 120;
/// Random states per task for the reward functions.
const STATES: usize = 200;

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= u64::from(x);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn f(&mut self, x: f64) {
        self.bytes(format!("{x:.11e};").as_bytes());
    }
    fn fs(&mut self, xs: &[f64]) {
        for &x in xs {
            self.f(x);
        }
    }
    fn b(&mut self, x: bool) {
        self.bytes(if x { b"T;" } else { b"F;" });
    }
    fn u(&mut self, x: usize) {
        self.bytes(format!("{x};").as_bytes());
    }
}

/// A small seeded generator (splitmix64) of uniform numbers in [lo, hi).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next() >> 11) as f64 / (1u64 << 53) as f64)
    }
    fn v3(&mut self, lo: f64, hi: f64) -> [f64; 3] {
        [0, 1, 2].map(|_| self.uniform(lo, hi))
    }
}

fn hash_eval(h: &mut Fnv, e: &MwEval) {
    h.fs(&[
        e.reward,
        e.obj_to_target,
        e.tcp_to_obj,
        e.grasp_reward,
        e.in_place,
    ]);
    h.b(e.success);
}

fn hash_episode(h: &mut Fnv, e: &MwEpisode) {
    for v in [
        e.target,
        e.obj_init,
        e.init_tcp,
        e.hand_init,
        e.init_left_pad,
        e.init_right_pad,
        e.aux_init,
    ] {
        h.fs(&v);
    }
    h.f(e.button_travel);
}

/// The hash of one task's seeded episodes.
fn rollout_hash(task: MetaWorldTask) -> u64 {
    let mut env = MetaWorld::new(&MetaWorldConfig::new(task), 3).expect("task builds");
    let mut obs = vec![0.0; OBS_DIM];
    let mut h = Fnv::new();
    for seed in SEEDS {
        let mut rng = Rng(seed ^ 0x5eed);
        env.reset_with_seed(seed, &mut obs).expect("reset");
        h.fs(&obs);
        h.fs(env.context());
        hash_episode(&mut h, env.episode());
        h.f(env.object_joint());
        h.fs(&env.tcp());
        for _ in 0..STEPS {
            // Slightly beyond [−1, 1] so that the clipping is exercised too.
            let action: Vec<f64> = (0..ACT_DIM).map(|_| rng.uniform(-1.2, 1.2)).collect();
            let step = env.step(&action, &mut obs).expect("step");
            h.fs(&obs);
            h.f(step.reward);
            h.b(step.terminated);
            h.b(step.truncated);
            hash_eval(&mut h, &step.info.eval);
            h.b(step.info.unstable);
            h.u(step.info.num_steps);
            h.f(env.object_joint());
            h.fs(&env.tcp());
            h.fs(&env.mocap_pos());
            if step.truncated {
                break;
            }
        }
    }
    h.0
}

/// A random state near the task's goal and object (so that the rewards' staged branches
/// are reached), with every value the reward functions read: the shared readings, and the
/// task's family's own readings through its typed view (the values are drawn in one fixed
/// order for every task, whichever the task reads).
fn random_state(rng: &mut Rng, task: MetaWorldTask, e: &MwEpisode) -> MwState {
    let near = |rng: &mut Rng, p: [f64; 3], r: f64| {
        let d = rng.v3(-r, r);
        [p[0] + d[0], p[1] + d[1], p[2] + d[2]]
    };
    let r = rng.uniform(0.0, 1.0) * 0.3;
    let obj = if rng.uniform(0.0, 1.0) < 0.5 {
        near(rng, e.target, r)
    } else {
        near(rng, e.obj_init, r)
    };
    let tcp = near(rng, obj, r);
    let hand = near(rng, tcp, 0.05);
    let gripper_opening = rng.uniform(0.0, 1.0);
    let left_pad = near(rng, tcp, 0.05);
    let right_pad = near(rng, tcp, 0.05);
    let grip = rng.uniform(-1.0, 1.0);
    let door_hinge = rng.uniform(-2.0, 0.2);
    let peg_head = near(rng, obj, 0.05);
    let hole_boxes = [0, 1, 2, 3].map(|_| near(rng, e.target, 0.1));
    let obj2 = near(rng, e.target, r);
    let stick_end = near(rng, obj, 0.1);
    let touching = rng.uniform(0.0, 1.0) < 0.5;
    let obj_quat = [0, 1, 2, 3].map(|_| rng.uniform(-1.0, 1.0));
    let joint = rng.uniform(-0.2, 1.6);
    let nut_centre = near(rng, obj, 0.1);
    use MetaWorldTask::*;
    let extra = match task {
        DoorOpen | DoorClose | DoorLock | DoorUnlock => {
            JointReading { joint: door_hinge }.into_extra()
        }
        PegInsertSide | PegUnplugSide => PegReadings {
            head: peg_head,
            hole_boxes,
        }
        .into_extra(),
        StickPush | StickPull => StickReadings {
            end: stick_end,
            touching,
        }
        .into_extra(),
        Hammer | LeverPull => JointReading { joint }.into_extra(),
        Disassemble | Assembly => NutReadings { centre: nut_centre }.into_extra(),
        _ => [0.0; EXTRA_DIM],
    };
    MwState {
        hand,
        gripper_opening,
        obj,
        obj_quat,
        obj2,
        tcp,
        left_pad,
        right_pad,
        grip,
        extra,
    }
}

/// The hash of one task's reward function on seeded random states of its seeded episodes.
fn evaluate_hash(task: MetaWorldTask) -> u64 {
    let mut env = MetaWorld::new(&MetaWorldConfig::new(task), 5).expect("task builds");
    let mut obs = vec![0.0; OBS_DIM];
    let mut h = Fnv::new();
    for seed in SEEDS {
        env.reset_with_seed(seed, &mut obs).expect("reset");
        let e = *env.episode();
        let mut rng = Rng(seed.wrapping_mul(31) ^ 0xe7a1);
        for _ in 0..STATES {
            let s = random_state(&mut rng, task, &e);
            hash_eval(&mut h, &tasks::evaluate(task, &s, &e));
        }
    }
    h.0
}

/// The golden hashes, one line per task in [`MetaWorldTask::ALL`] order: the rollout
/// hash and the reward-function hash.
const GOLDEN: &[(MetaWorldTask, u64, u64)] = &[
    (
        MetaWorldTask::Reach,
        0x9d64_8169_35b2_0df2,
        0xa4ed_0898_d73a_b732,
    ),
    (
        MetaWorldTask::Push,
        0xeae8_8ade_569e_92ef,
        0x465c_9543_19b0_816f,
    ),
    (
        MetaWorldTask::PickPlace,
        0x7d96_818d_361b_f8f3,
        0x353a_0394_da11_97d5,
    ),
    (
        MetaWorldTask::DoorOpen,
        0x6a5e_51a1_812d_db20,
        0x88de_394f_24f9_87a8,
    ),
    (
        MetaWorldTask::DrawerClose,
        0x8d57_a578_aa60_2b50,
        0xb907_938c_77af_d6a2,
    ),
    (
        MetaWorldTask::ButtonPress,
        0xc474_6bd7_60d2_fe45,
        0xae6c_303d_b4b6_c460,
    ),
    (
        MetaWorldTask::WindowOpen,
        0x4dda_1653_3813_d948,
        0x02ee_f29f_3a70_0644,
    ),
    (
        MetaWorldTask::PegInsertSide,
        0x05cd_1c43_cbfc_63a4,
        0xebd5_d519_301e_baef,
    ),
    (
        MetaWorldTask::ReachWall,
        0xaf59_8bc7_5237_30ea,
        0xb615_6e1a_35df_c329,
    ),
    (
        MetaWorldTask::PushWall,
        0xe70f_aa04_5c45_807e,
        0xbef1_c658_a7ee_94cd,
    ),
    (
        MetaWorldTask::PickPlaceWall,
        0x6476_ad64_97b0_d773,
        0xd89f_db39_8c2f_85a1,
    ),
    (
        MetaWorldTask::DrawerOpen,
        0xdeac_0441_4a5b_ddb1,
        0x7856_a321_d2bf_be02,
    ),
    (
        MetaWorldTask::WindowClose,
        0xbae9_d1a8_96ad_33a8,
        0x2019_3456_8d2a_d4ab,
    ),
    (
        MetaWorldTask::ButtonPressWall,
        0x6794_10d5_19a4_248b,
        0x2a59_9a5e_8673_7b7e,
    ),
    (
        MetaWorldTask::ButtonPressTopdown,
        0x1b70_90bb_4ef0_c5d4,
        0x6d79_eb60_097f_4f3a,
    ),
    (
        MetaWorldTask::ButtonPressTopdownWall,
        0x5490_1ab1_455f_bbf8,
        0xc053_5242_4f31_f911,
    ),
    (
        MetaWorldTask::DoorClose,
        0xce32_5653_04ab_cd44,
        0x0476_c095_3cc8_7ff2,
    ),
    (
        MetaWorldTask::PlateSlide,
        0x282f_eca9_712d_fc4f,
        0x7ef5_0db9_b539_9c75,
    ),
    (
        MetaWorldTask::HandlePress,
        0xc62d_f17f_c06c_4db2,
        0x635a_21e7_ccf4_4973,
    ),
    (
        MetaWorldTask::HandlePressSide,
        0x8c33_7090_74e1_879b,
        0xea58_54ff_a97f_f36e,
    ),
    (
        MetaWorldTask::PlateSlideSide,
        0xbb4e_8ca7_5011_f3ce,
        0x5365_b9f6_df5c_1772,
    ),
    (
        MetaWorldTask::PlateSlideBack,
        0xfb43_5155_6967_2d75,
        0x54dd_fec6_3b4b_1da9,
    ),
    (
        MetaWorldTask::PlateSlideBackSide,
        0xf8c2_129f_d4e2_17cd,
        0xc870_0b64_e753_30da,
    ),
    (
        MetaWorldTask::HandlePull,
        0x6166_62e3_590c_924d,
        0xb936_955c_7981_3e52,
    ),
    (
        MetaWorldTask::HandlePullSide,
        0x991e_0172_5dad_aa25,
        0x82bd_ee26_75e2_8917,
    ),
    (
        MetaWorldTask::CoffeeButton,
        0x5d27_b107_f358_826a,
        0x539b_cb54_e443_cd14,
    ),
    (
        MetaWorldTask::FaucetOpen,
        0x4fa2_eac8_dbbe_5220,
        0x5f60_4e7a_e5c4_b17e,
    ),
    (
        MetaWorldTask::FaucetClose,
        0x9d16_ecf7_d32a_b13b,
        0xf696_baf2_7b29_f06a,
    ),
    (
        MetaWorldTask::DialTurn,
        0xbacc_b848_8cce_03fb,
        0xfce5_35dd_0c4a_e5fb,
    ),
    (
        MetaWorldTask::HandInsert,
        0x4bda_4eba_ae46_7685,
        0x39e5_c77b_e635_878f,
    ),
    (
        MetaWorldTask::PickOutOfHole,
        0x5777_5fe4_9c57_d861,
        0xeb99_ea2e_34d5_a8e9,
    ),
    (
        MetaWorldTask::PushBack,
        0xe9d1_d92f_b514_b648,
        0x8a1c_2408_7834_7a07,
    ),
    (
        MetaWorldTask::Sweep,
        0x3a3d_e56f_5c44_bd5e,
        0x0744_e004_1b14_ba51,
    ),
    (
        MetaWorldTask::SweepInto,
        0x2fc1_50a3_71ac_8139,
        0x02e5_8285_b228_3ac5,
    ),
    (
        MetaWorldTask::Soccer,
        0xcf37_c963_e1a4_68be,
        0xbc6c_f92d_4d52_0fca,
    ),
    (
        MetaWorldTask::CoffeePush,
        0x4c1d_defc_a626_5644,
        0x7f60_2cfd_a1aa_0e46,
    ),
    (
        MetaWorldTask::CoffeePull,
        0xccaa_9f28_017c_3737,
        0xdf19_8d21_429d_def1,
    ),
    (
        MetaWorldTask::StickPush,
        0xa088_5ab8_c954_7eee,
        0xd2bc_5476_02a9_52f5,
    ),
    (
        MetaWorldTask::StickPull,
        0xdb5f_822e_89f5_69fd,
        0x9fe4_4d54_90e7_2dae,
    ),
    (
        MetaWorldTask::Basketball,
        0xba96_19a1_ce91_a81c,
        0xfc53_74c5_1698_146a,
    ),
    (
        MetaWorldTask::BinPicking,
        0xa7c0_17c2_d0c0_6e70,
        0xe2ee_a6fa_cd6b_1679,
    ),
    (
        MetaWorldTask::DoorLock,
        0x231a_794f_eb06_1180,
        0xd1c7_c4b3_a683_a526,
    ),
    (
        MetaWorldTask::DoorUnlock,
        0xf9a4_4b15_7547_9d89,
        0xac90_e811_f35d_5035,
    ),
    (
        MetaWorldTask::BoxClose,
        0x0a65_6e80_7a80_4f70,
        0x0b3b_aa5c_9e76_479a,
    ),
    (
        MetaWorldTask::PegUnplugSide,
        0xdc5c_8fe3_c52c_926f,
        0x1537_0093_5289_ddf6,
    ),
    (
        MetaWorldTask::ShelfPlace,
        0xae61_effa_638e_6a08,
        0xee05_5e79_6d01_6aa1,
    ),
    (
        MetaWorldTask::Hammer,
        0x044a_0397_4013_3fd7,
        0x9f88_6220_a4ef_a352,
    ),
    (
        MetaWorldTask::LeverPull,
        0x081c_d000_d184_7982,
        0x29df_f471_839c_83b3,
    ),
    (
        MetaWorldTask::Disassemble,
        0xe184_ef62_1fc1_529b,
        0x1cfa_fbde_2a87_f279,
    ),
    (
        MetaWorldTask::Assembly,
        0x0ec6_e449_3b2e_ad0b,
        0xd258_57a6_c625_2265,
    ),
];

fn check(name: &str, f: fn(MetaWorldTask) -> u64, pick: fn(&(MetaWorldTask, u64, u64)) -> u64) {
    let mut wrong = Vec::new();
    for (k, task) in MetaWorldTask::ALL.into_iter().enumerate() {
        let got = f(task);
        let want = GOLDEN.get(k).filter(|g| g.0 == task).map(pick);
        println!("{name} {task:?} {got:#018x}");
        if want != Some(got) {
            wrong.push(format!("{task:?}: {got:#018x}, golden {want:x?}"));
        }
    }
    assert!(
        wrong.is_empty(),
        "{name} hashes changed:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn every_task_rolls_out_as_its_golden_hash() {
    check("rollout", rollout_hash, |g| g.1);
}

#[test]
fn every_reward_function_evaluates_as_its_golden_hash() {
    check("evaluate", evaluate_hash, |g| g.2);
}
