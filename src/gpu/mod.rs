pub mod context {}
