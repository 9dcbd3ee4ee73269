//! Materials: what a scene names, turned into a [`Bsdf`] and a shading normal at a hit.
//!
//! A material without textures is one BSDF with constant parameters, handed out as it is: that path
//! costs one branch. A textured material keeps a [`Template`], the reflectance model with each of its
//! colour and number parameters a [`Texture`], and builds the BSDF at every hit from the values its
//! textures take at the hit's (u, v) — by the same constructors the builder uses for constants, so a
//! constant texture gives exactly the untextured BSDF. A [`NormalMap`] may turn the shading normal.

use crate::bsdf::microfacet::Ggx;
use crate::bsdf::{
    Bsdf, Conductor, CookTorrance, Dielectric, Eon, Fresnel, Fujii, Geometry, Lambert, Measured, MetalRough, Mirror,
    OrenNayar, Plastic, RoughPlastic, SpecularForm,
};
use crate::color::Rgb;
use crate::geometry::Tangents;
use crate::math::Frame;
use crate::scene::Hit;
use crate::texture::{Image, NormalMap, Texel, Texture};
use glam::{Vec2, Vec3};

/// A named material of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name given in the scene file.
    pub name: String,
    /// The reflectance model: the material's, when it has no textures; for a textured material, the
    /// model at its textures' mean values (a stand-in where one BSDF must represent the material).
    pub bsdf: Bsdf,
    /// The textures, if any parameter has one or there is a normal map.
    pub textures: Option<Box<Textured>>,
    /// Reflects on the side of its shading normal only: black seen from behind (`sides = "front"`).
    pub front_only: bool,
}

/// The textured part of a material.
#[derive(Clone, Debug, PartialEq)]
pub struct Textured {
    /// The model with its parameters as textures.
    pub template: Template,
    /// Turns the shading normal, if present.
    pub normal_map: Option<NormalMap>,
}

/// What a material gives the integrator at a hit.
#[derive(Clone, Debug, PartialEq)]
pub struct Shading {
    /// The BSDF there.
    pub bsdf: Bsdf,
    /// The unit shading normal its frame is built around, on the side of the shape's geometric
    /// normal as the hit's own shading normal is (the integrator turns both toward the viewer).
    pub normal: Vec3,
    /// ∂p/∂u there, for an anisotropic BSDF only: its first axis (`roughness_u`) lies along it.
    pub tangent: Option<Vec3>,
}

impl Shading {
    /// The BSDF's frame about `n` (the shading normal, turned as the integrator turns it): its first
    /// tangent along ∂p/∂u for an anisotropic BSDF, as Mitsuba's shading frame; otherwise (and where
    /// ∂p/∂u is degenerate or along `n`) any frame, which an isotropic BSDF cannot tell apart.
    #[inline]
    pub fn frame(&self, n: Vec3) -> Frame {
        match self.tangent {
            Some(t) if (t - n * n.dot(t)).length_squared() > 1e-12 * t.length_squared() => {
                Frame::from_normal_tangent(n, t)
            }
            _ => Frame::from_normal(n),
        }
    }
}

impl Material {
    /// A material with constant parameters.
    pub fn new(name: impl Into<String>, bsdf: Bsdf) -> Self {
        Material { name: name.into(), bsdf, textures: None, front_only: false }
    }

    /// A material from a template and an optional normal map; without textures in either, the same as
    /// [`Material::new`] with the template's BSDF.
    pub fn from_template(name: impl Into<String>, template: Template, normal_map: Option<NormalMap>) -> Self {
        let name = name.into();
        match template.constant_bsdf() {
            Some(bsdf) if normal_map.is_none() => Material::new(name, bsdf),
            _ => Material {
                name,
                bsdf: template.mean_bsdf(),
                textures: Some(Box::new(Textured { template, normal_map })),
                front_only: false,
            },
        }
    }

    /// The BSDF and shading normal at a hit seen from direction `wo` (toward the viewer); `tangents`
    /// gives ∂p/∂u and ∂p/∂v there, and is called only by a normal map (see
    /// [`crate::scene::Scene::shading`]). A front-only material seen from behind its shading normal
    /// (the normal map's, where there is one, as Mitsuba's BSDFs judge the side in their shading frame)
    /// is black there: a Lambert of reflectance 0, which every integrator path already treats as
    /// reflecting nothing.
    #[inline]
    pub fn shading(&self, hit: &Hit, wo: Vec3, tangents: impl FnOnce() -> Tangents) -> Shading {
        let shading = match &self.textures {
            None => {
                let bsdf = self.bsdf.clone();
                // An anisotropic BSDF's axes follow ∂p/∂u (as Mitsuba's shading frame does).
                let tangent = bsdf.is_anisotropic().then(|| tangents().dpdu);
                Shading { bsdf, normal: hit.shading_normal, tangent }
            }
            Some(t) => t.shading(hit, tangents),
        };
        if self.front_only && shading.normal.dot(wo) <= 0.0 {
            return Shading { bsdf: Bsdf::Lambert(Lambert { reflectance: Rgb::ZERO }), ..shading };
        }
        shading
    }

    /// Whether the material reads texture coordinates (a texture or a normal map).
    pub fn is_textured(&self) -> bool {
        self.textures.is_some()
    }

    /// The images the material reads (an image shared by several textures appears once per use).
    pub fn images(&self) -> Vec<ImageRef> {
        self.textures.as_ref().map_or_else(Vec::new, |t| t.images())
    }
}

/// One image a material reads, for the memory estimate: its address (to count an image shared by
/// several textures once) and its size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ImageRef {
    /// Identifies the image (its address; never dereferenced).
    pub address: usize,
    /// Bytes of texels.
    pub bytes: usize,
}

impl ImageRef {
    fn of<T: Texel>(image: &Image<T>) -> Self {
        ImageRef { address: std::ptr::from_ref(image) as usize, bytes: image.bytes() }
    }
}

impl Textured {
    /// The BSDF and shading normal at a hit.
    pub fn shading(&self, hit: &Hit, tangents: impl FnOnce() -> Tangents) -> Shading {
        let bsdf = self.template.bsdf(hit.uv);
        let t = (self.normal_map.is_some() || bsdf.is_anisotropic()).then(tangents);
        let normal = match (&self.normal_map, t) {
            (Some(map), Some(t)) => map.perturb(hit.uv, hit.shading_normal, t.dpdu, t.dpdv),
            _ => hit.shading_normal,
        };
        let tangent = t.filter(|_| bsdf.is_anisotropic()).map(|t| t.dpdu);
        Shading { bsdf, normal, tangent }
    }

    fn images(&self) -> Vec<ImageRef> {
        let (mut colours, mut numbers) = (Vec::new(), Vec::new());
        self.template.visit(
            &mut |t| {
                if let Texture::Image(i) = t {
                    colours.push(ImageRef::of(&*i.image));
                }
            },
            &mut |t| {
                if let Texture::Image(i) = t {
                    numbers.push(ImageRef::of(&*i.image));
                }
            },
        );
        colours.extend(numbers);
        if let Some(map) = &self.normal_map {
            colours.push(ImageRef::of(&*map.texture.image));
        }
        colours
    }
}

/// A reflectance model whose colour and number parameters are textures; [`Template::bsdf`] evaluates
/// them at a point and builds the [`Bsdf`]. The settings that are not textured (a Phong exponent, an
/// index of refraction, the choice of G) are plain values. The builder (`scene::build`) has already
/// validated every value a texture can take.
#[derive(Clone, Debug, PartialEq)]
pub enum Template {
    /// [`Lambert`].
    Lambert {
        /// ρ.
        reflectance: Texture<Rgb>,
    },
    /// [`OrenNayar`], the qualitative model.
    OrenNayar {
        /// ρ.
        reflectance: Texture<Rgb>,
        /// σ, radians.
        sigma: Texture<f32>,
    },
    /// [`Fujii`].
    Fujii {
        /// ρ.
        reflectance: Texture<Rgb>,
        /// r ∈ [0, 1].
        roughness: Texture<f32>,
    },
    /// [`Eon`].
    Eon {
        /// ρ.
        reflectance: Texture<Rgb>,
        /// r ∈ [0, 1].
        roughness: Texture<f32>,
    },
    /// [`Plastic`].
    Plastic {
        /// kd.
        diffuse: Texture<Rgb>,
        /// ks.
        specular: Texture<Rgb>,
        /// The Phong exponent.
        shininess: f32,
        /// Classic or normalised.
        form: SpecularForm,
    },
    /// [`CookTorrance`].
    CookTorrance {
        /// Oren-Nayar albedo.
        diffuse: Texture<Rgb>,
        /// F0.
        specular: Texture<Rgb>,
        /// σ, α = σ².
        roughness: Texture<f32>,
        /// The diffuse–specular mix.
        metalness: Texture<f32>,
        /// σ of the diffuse part; `None`: the roughness.
        diffuse_sigma: Option<Texture<f32>>,
        /// Smith or Schlick-GGX.
        geometry: Geometry,
        /// Kulla-Conty compensation.
        multiscatter: bool,
    },
    /// [`Conductor`].
    Conductor {
        /// Roughness along the frame's first tangent (and the second, when isotropic).
        roughness_u: Texture<f32>,
        /// Roughness along the second tangent; `None`: isotropic.
        roughness_v: Option<Texture<f32>>,
        /// The Fresnel term.
        fresnel: FresnelTemplate,
        /// Kulla-Conty compensation.
        multiscatter: bool,
    },
    /// [`MetalRough`].
    MetalRough {
        /// c.
        base_color: Texture<Rgb>,
        /// m.
        metallic: Texture<f32>,
        /// r, α = r².
        roughness: Texture<f32>,
        /// Kulla-Conty compensation.
        multiscatter: bool,
    },
    /// [`RoughPlastic`].
    RoughPlastic {
        /// Base albedo.
        diffuse: Texture<Rgb>,
        /// Coat roughness.
        roughness: Texture<f32>,
        /// Coat index of refraction.
        ior: f32,
    },
    /// [`Mirror`].
    Mirror {
        /// Reflectance.
        reflectance: Texture<Rgb>,
    },
    /// [`Dielectric`].
    Glass {
        /// Index of refraction.
        ior: f32,
        /// Colour of the refracted light.
        transmittance: Texture<Rgb>,
    },
    /// [`Measured`]: a table, no parameter to texture.
    Measured(Measured),
}

/// A conductor's Fresnel term: fixed (a named metal, η and κ), or F82-tint with textured colours.
#[derive(Clone, Debug, PartialEq)]
pub enum FresnelTemplate {
    /// The same everywhere.
    Fixed(Fresnel),
    /// [`Fresnel::f82_tint`] of two colours.
    F82Tint {
        /// F0.
        base_color: Texture<Rgb>,
        /// The tint at 82°.
        specular_color: Texture<Rgb>,
    },
}

impl Template {
    /// The BSDF at surface coordinates `uv`.
    pub fn bsdf(&self, uv: Vec2) -> Bsdf {
        self.bsdf_with(&|t: &Texture<Rgb>| t.eval(uv), &|t: &Texture<f32>| t.eval(uv))
    }

    /// The BSDF when no parameter varies; `None` if one does.
    pub fn constant_bsdf(&self) -> Option<Bsdf> {
        let (mut colours, mut numbers) = (true, true);
        self.visit(&mut |t| colours &= t.constant().is_some(), &mut |t| numbers &= t.constant().is_some());
        (colours && numbers).then(|| self.mean_bsdf())
    }

    /// The BSDF of every texture's mean value.
    pub fn mean_bsdf(&self) -> Bsdf {
        self.bsdf_with(&Texture::mean, &Texture::mean)
    }

    /// The BSDF with each colour parameter `colour(texture)` and each number `number(texture)`.
    fn bsdf_with(&self, colour: &dyn Fn(&Texture<Rgb>) -> Rgb, number: &dyn Fn(&Texture<f32>) -> f32) -> Bsdf {
        match self {
            Template::Lambert { reflectance } => Bsdf::Lambert(Lambert { reflectance: colour(reflectance) }),
            Template::OrenNayar { reflectance, sigma } => {
                Bsdf::OrenNayar(OrenNayar::new(colour(reflectance), number(sigma)))
            }
            Template::Fujii { reflectance, roughness } => {
                Bsdf::Fujii(Fujii { reflectance: colour(reflectance), roughness: number(roughness) })
            }
            Template::Eon { reflectance, roughness } => {
                Bsdf::Eon(Eon { reflectance: colour(reflectance), roughness: number(roughness) })
            }
            Template::Plastic { diffuse, specular, shininess, form } => Bsdf::Plastic(Plastic {
                diffuse: colour(diffuse),
                specular: colour(specular),
                shininess: *shininess,
                form: *form,
            }),
            Template::CookTorrance {
                diffuse,
                specular,
                roughness,
                metalness,
                diffuse_sigma,
                geometry,
                multiscatter,
            } => {
                let r = number(roughness);
                let sigma = diffuse_sigma.as_ref().map_or(r, number);
                Bsdf::CookTorrance(
                    CookTorrance::new(colour(diffuse), sigma, colour(specular), r, number(metalness), *geometry)
                        .with_multiscatter(*multiscatter),
                )
            }
            Template::Conductor { roughness_u, roughness_v, fresnel, multiscatter } => {
                let ggx = match roughness_v {
                    None => Ggx::from_roughness(number(roughness_u)),
                    Some(v) => Ggx::from_roughness_xy(number(roughness_u), number(v)),
                };
                let fresnel = match fresnel {
                    FresnelTemplate::Fixed(f) => *f,
                    FresnelTemplate::F82Tint { base_color, specular_color } => {
                        Fresnel::f82_tint(colour(base_color), colour(specular_color))
                    }
                };
                Bsdf::Conductor(Conductor::new(ggx, fresnel, *multiscatter))
            }
            Template::MetalRough { base_color, metallic, roughness, multiscatter } => Bsdf::MetalRough(
                MetalRough::new(colour(base_color), number(metallic), number(roughness), *multiscatter),
            ),
            Template::RoughPlastic { diffuse, roughness, ior } => {
                Bsdf::RoughPlastic(RoughPlastic::new(colour(diffuse), number(roughness), *ior))
            }
            Template::Mirror { reflectance } => Bsdf::Mirror(Mirror { reflectance: colour(reflectance) }),
            Template::Glass { ior, transmittance } => {
                Bsdf::Dielectric(Dielectric { ior: *ior, transmittance: colour(transmittance) })
            }
            Template::Measured(m) => Bsdf::Measured(m.clone()),
        }
    }

    /// Calls `colour` on every colour texture and `number` on every number texture.
    pub fn visit(&self, colour: &mut dyn FnMut(&Texture<Rgb>), number: &mut dyn FnMut(&Texture<f32>)) {
        match self {
            Template::Lambert { reflectance } | Template::Mirror { reflectance } => colour(reflectance),
            Template::Glass { transmittance, .. } => colour(transmittance),
            Template::Measured(_) => {}
            Template::OrenNayar { reflectance, sigma: n }
            | Template::Fujii { reflectance, roughness: n }
            | Template::Eon { reflectance, roughness: n }
            | Template::RoughPlastic { diffuse: reflectance, roughness: n, .. } => {
                colour(reflectance);
                number(n);
            }
            Template::Plastic { diffuse, specular, .. } => {
                colour(diffuse);
                colour(specular);
            }
            Template::CookTorrance { diffuse, specular, roughness, metalness, diffuse_sigma, .. } => {
                colour(diffuse);
                colour(specular);
                number(roughness);
                number(metalness);
                if let Some(s) = diffuse_sigma {
                    number(s);
                }
            }
            Template::Conductor { roughness_u, roughness_v, fresnel, .. } => {
                number(roughness_u);
                if let Some(v) = roughness_v {
                    number(v);
                }
                if let FresnelTemplate::F82Tint { base_color, specular_color } = fresnel {
                    colour(base_color);
                    colour(specular_color);
                }
            }
            Template::MetalRough { base_color, metallic, roughness, .. } => {
                colour(base_color);
                number(metallic);
                number(roughness);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::texture::{Checkerboard, UvTransform};

    /// For materials without a normal map, which never ask.
    fn no_tangents() -> Tangents {
        unreachable!("only normal maps ask for tangents")
    }

    fn hit(uv: Vec2) -> Hit {
        Hit { t: 1.0, point: Vec3::ZERO, normal: Vec3::Z, shading_normal: Vec3::Z, uv, object: 0, prim: 0 }
    }

    #[test]
    fn constant_templates_make_untextured_materials() {
        let t = Template::MetalRough {
            base_color: Texture::Constant(Rgb::new(0.8, 0.5, 0.2)),
            metallic: Texture::Constant(0.3),
            roughness: Texture::Constant(0.6),
            multiscatter: true,
        };
        let m = Material::from_template("m", t, None);
        assert!(m.textures.is_none());
        assert_eq!(m.bsdf, Bsdf::MetalRough(MetalRough::new(Rgb::new(0.8, 0.5, 0.2), 0.3, 0.6, true)));
        assert_eq!(m.shading(&hit(Vec2::new(0.3, 0.9)), Vec3::Z, no_tangents).bsdf, m.bsdf);
        assert!(m.images().is_empty());
    }

    #[test]
    fn a_front_only_material_is_black_from_behind() {
        let mut m = Material::new("m", Bsdf::Lambert(Lambert { reflectance: Rgb::splat(0.5) }));
        let black = Bsdf::Lambert(Lambert { reflectance: Rgb::ZERO });
        let from = |m: &Material, wo: Vec3| m.shading(&hit(Vec2::ZERO), wo, no_tangents).bsdf;
        assert_eq!(from(&m, Vec3::NEG_Z), m.bsdf, "two-sided by default");
        m.front_only = true;
        assert_eq!(from(&m, Vec3::new(0.3, 0.0, 1.0).normalize()), m.bsdf);
        assert_eq!(from(&m, Vec3::new(0.3, 0.0, -1.0).normalize()), black);
        assert_eq!(from(&m, Vec3::X), black, "grazing counts as behind, as Mitsuba's cos θ > 0 test");
    }

    #[test]
    fn textured_parameters_follow_the_hit() {
        let board = Checkerboard { even: 0.2f32, odd: 0.8, uv: UvTransform::IDENTITY };
        let t = Template::Conductor {
            roughness_u: Texture::Checkerboard(board),
            roughness_v: None,
            fresnel: FresnelTemplate::F82Tint {
                base_color: Texture::Constant(Rgb::splat(0.9)),
                specular_color: Texture::Constant(Rgb::ONE),
            },
            multiscatter: false,
        };
        let m = Material::from_template("m", t, None);
        assert!(m.textures.is_some());
        let at = |u: f32| m.shading(&hit(Vec2::new(u, 0.25)), Vec3::Z, no_tangents).bsdf;
        let with = |r: f32| {
            Bsdf::Conductor(Conductor::new(Ggx::from_roughness(r), Fresnel::f82_tint(Rgb::splat(0.9), Rgb::ONE), false))
        };
        assert_eq!(at(0.25), with(0.2));
        assert_eq!(at(0.75), with(0.8));
        // The stand-in BSDF takes the mean roughness.
        assert_eq!(m.bsdf, with(0.5));
    }
}
