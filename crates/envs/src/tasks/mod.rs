//! The task families.

pub mod beer_pong;
pub mod box_pushing;
pub mod hopper_jump;
pub mod metaworld;
pub mod reacher;
pub mod table_tennis;
