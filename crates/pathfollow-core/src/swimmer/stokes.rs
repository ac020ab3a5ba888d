//! The swimmer's body (helix tube and head) handed to the Stokes solver of [`crate::hydro`].

use super::{Resistance, StokesMethod, SwimmerParams};
use crate::Error;

/// The Stokes resistance of the swimmer's whole body (helix tube and head with their
/// hydrodynamic interaction) about the helix centre, body frame: through the disk cache with
/// `std`, computed with `alloc` only, unavailable without a heap.
pub(super) fn swimmer_resistance(
    params: &SwimmerParams,
    method: StokesMethod,
) -> Result<Resistance, Error> {
    #[cfg(feature = "alloc")]
    {
        use crate::hydro;
        let body = hydro_body(params);
        let method = match method {
            StokesMethod::Reference => hydro::Method::Reference,
            StokesMethod::Fast => hydro::Method::Fast,
        };
        let origin = crate::Vector3::zeros();
        #[cfg(feature = "std")]
        return hydro::cache::resistance(&body, params.viscosity, method, &origin);
        #[cfg(not(feature = "std"))]
        return hydro::resistance(&body, params.viscosity, method, &origin);
    }
    #[cfg(not(feature = "alloc"))]
    {
        let _ = (params, method);
        Err(Error::OutOfRange {
            name: "Stokes hydrodynamics without the `alloc` feature",
            value: 0.0,
            expected: "ResistiveForceTheory or Custom (the Stokes solve needs a heap)",
        })
    }
}

/// The swimmer as a [`crate::hydro::Body`]: the helix at phase 0 (the centre-line
/// `(h phi, R cos phi, +-R sin phi)` of [`super::HelixGeometry`]) and the head in front, flush
/// against the centre-line's end plane as [`super::head_centre`] places it.
#[cfg(feature = "alloc")]
pub(crate) fn hydro_body(params: &SwimmerParams) -> crate::hydro::Body {
    use super::HeadShape;
    use crate::hydro::{AttachedHead, Body, HelicalTube, Shape, Side};
    let head = params.head.map(|head| AttachedHead {
        shape: match head.shape {
            HeadShape::Cylinder => Shape::Cylinder {
                length: head.length,
                diameter: head.diameter,
            },
            HeadShape::Sphere => Shape::Sphere {
                diameter: head.diameter,
            },
            HeadShape::Spheroid => Shape::Spheroid {
                length: head.length,
                diameter: head.diameter,
            },
        },
        side: Side::Front,
        gap: 0.0,
    });
    Body::Helix {
        tail: HelicalTube {
            helix: params.helix,
            phase: 0.0,
        },
        head,
    }
}
