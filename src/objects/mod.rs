//! The object library: procedural bottles, bowls, mugs and cans in the NOCS canonical frame,
//! with hollow collision made of convex pieces, split into benchmark and training instances.

mod appearance;
mod category;
mod collision;
mod generate;
mod library;
pub mod mesh;
mod shape;
mod sheet;

pub use appearance::{
    COLOUR_NAMES, COLOURS, Colour, Label, Material, ObjectLook, Pattern, TRANSPARENT, colour_index,
    delta_e, to_lab,
};
pub use category::{
    Category, HANDLE_BAR_PRIOR, NECK_DIAMETER_PRIOR, RIM_THICKNESS_PRIOR, Symmetry,
};
pub use collision::CollisionPiece;
pub use generate::{
    BENCHMARK_PER_CATEGORY, DEFAULT_SEED, GeneratedObject, TRAIN_PER_CATEGORY, generate_instance,
    generate_library, write_library,
};
pub use library::{
    COLLISION_GROUP, GraspFeatures, GraspOption, Library, LibraryError, ObjectRecord, Split,
    grasp_options, load_collision, object_body, upright_pose,
};
pub use shape::{Handle, Shape};
pub use sheet::{SheetError, contact_sheet};
