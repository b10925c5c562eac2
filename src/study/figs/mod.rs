//! The paper's figures, one per file: each runs its sweep (periodic cell,
//! exact theory and finite specimen per point) and its checks.

mod fig2;
mod fig3;
mod fig4;
mod fig5;
mod fig6;
mod fig8;
mod fig9;

pub use fig2::*;
pub use fig3::*;
pub use fig4::*;
pub use fig5::*;
pub use fig6::*;
pub use fig8::*;
pub use fig9::*;
