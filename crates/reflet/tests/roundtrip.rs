//! Property: any scene description, written back by serialisation (TOML or JSON), parses to the same
//! description. Descriptions are generated at random, valid or not (the builder is not involved), with
//! every field, every variant, and names that need quoting.

use proptest::collection::{btree_map, vec};
use proptest::prelude::*;
use reflet::scene::SceneFormat;
use reflet::scene::desc::*;
use reflet::scene::load::parse;

/// Finite numbers of every magnitude and sign (JSON has no NaN or infinity; TOML would keep them).
fn num() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -10.0f32..10.0,
        1 => Just(0.0f32),
        1 => Just(-0.0f32),
        1 => proptest::num::f32::NORMAL | proptest::num::f32::SUBNORMAL,
        1 => Just(f32::MAX),
        1 => Just(f32::MIN_POSITIVE),
    ]
}

fn v3() -> impl Strategy<Value = Vec3Desc> {
    [num(), num(), num()]
}

fn rgb() -> impl Strategy<Value = RgbDesc> {
    [num(), num(), num()].prop_map(RgbDesc)
}

/// Names with spaces, quotes, dots, backslashes, non-ASCII letters and control characters.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![3 => "[a-z][a-z0-9_-]{0,8}", 1 => "\\PC{0,12}", 1 => "[ .\"'\\\\\\t\\n#=é漢\\u{7f}]{1,6}"]
}

fn text() -> impl Strategy<Value = Option<String>> {
    proptest::option::of("\\PC{0,30}")
}

fn render() -> impl Strategy<Value = RenderDesc> {
    let sampler = prop_oneof![Just(SamplerDesc::Sobol), Just(SamplerDesc::Stratified), Just(SamplerDesc::Independent)];
    let display = prop_oneof![Just(DisplayDesc::Srgb), Just(DisplayDesc::Linear)];
    let strategy = prop_oneof![Just(StrategyDesc::Mis), Just(StrategyDesc::Light), Just(StrategyDesc::Bsdf)];
    let integrator = prop_oneof![
        Just(IntegratorDesc::Direct),
        (any::<u32>(), any::<u32>(), strategy, proptest::option::of(num())).prop_map(
            |(max_depth, rr_depth, strategy, clamp_biased)| IntegratorDesc::Path {
                max_depth,
                rr_depth,
                strategy,
                clamp_biased
            }
        ),
    ];
    let filter = prop_oneof![
        Just(PixelFilterDesc::Box),
        num().prop_map(|radius| PixelFilterDesc::Tent { radius }),
        num().prop_map(|stddev| PixelFilterDesc::Gaussian { stddev }),
    ];
    (any::<u32>(), any::<u32>(), any::<u32>(), any::<u64>(), sampler, integrator, rgb(), display, any::<bool>(), filter)
        .prop_map(|(width, height, spp, seed, sampler, integrator, background, display, denoise, filter)| RenderDesc {
            width,
            height,
            spp,
            seed,
            sampler,
            integrator,
            background,
            display,
            denoise,
            filter,
        })
}

fn camera() -> impl Strategy<Value = CameraDesc> {
    (v3(), v3(), v3(), num()).prop_map(|(position, look_at, up, fov_y)| CameraDesc { position, look_at, up, fov_y })
}

fn uv_scale() -> impl Strategy<Value = UvScaleDesc> {
    [num(), num()].prop_map(UvScaleDesc)
}

fn wrap() -> impl Strategy<Value = WrapDesc> {
    let mode = prop_oneof![Just(WrapModeDesc::Repeat), Just(WrapModeDesc::Clamp), Just(WrapModeDesc::Mirror)];
    [mode.clone(), mode].prop_map(WrapDesc)
}

fn filter() -> impl Strategy<Value = FilterDesc> {
    prop_oneof![Just(FilterDesc::Bilinear), Just(FilterDesc::Nearest)]
}

/// Image and checkerboard textures of values drawn by `value`, every option given or not.
fn texture<V: std::fmt::Debug + Clone + 'static, S: Strategy<Value = V> + 'static>(
    value: fn() -> S,
) -> impl Strategy<Value = TextureDesc<V>> {
    use proptest::option::of;
    let encoding = prop_oneof![Just(EncodingDesc::Srgb), Just(EncodingDesc::Linear)];
    let channel = prop_oneof![
        Just(ChannelDesc::R),
        Just(ChannelDesc::G),
        Just(ChannelDesc::B),
        Just(ChannelDesc::A),
        Just(ChannelDesc::Luminance)
    ];
    prop_oneof![
        (name(), wrap(), filter(), uv_scale(), [num(), num()], of(encoding), of(channel), of(value())).prop_map(
            |(file, wrap, filter, scale, offset, encoding, channel, factor)| TextureDesc::Image {
                file,
                wrap,
                filter,
                scale,
                offset,
                encoding,
                channel,
                factor
            }
        ),
        (value(), value(), uv_scale(), [num(), num()])
            .prop_map(|(even, odd, scale, offset)| TextureDesc::Checkerboard { even, odd, scale, offset }),
    ]
}

// Boxed, as the composite strategies would otherwise overflow the test thread's stack.
fn colour() -> BoxedStrategy<ColourDesc> {
    prop_oneof![3 => rgb().prop_map(ColourDesc::Constant), 1 => texture(rgb).prop_map(ColourDesc::Texture)].boxed()
}

fn scalar() -> BoxedStrategy<ScalarDesc> {
    prop_oneof![3 => num().prop_map(ScalarDesc::Constant), 1 => texture(num).prop_map(ScalarDesc::Texture)].boxed()
}

fn normal_map() -> BoxedStrategy<Option<NormalMapDesc>> {
    proptest::option::of((name(), num(), wrap(), filter(), uv_scale(), [num(), num()]).prop_map(
        |(file, strength, wrap, filter, scale, offset)| NormalMapDesc { file, strength, wrap, filter, scale, offset },
    ))
    .boxed()
}

fn material() -> BoxedStrategy<MaterialDesc> {
    use proptest::option::of;
    let form = prop_oneof![Just(SpecularFormDesc::Classic), Just(SpecularFormDesc::Normalized)];
    let geometry = prop_oneof![Just(GeometryDesc::Smith), Just(GeometryDesc::SchlickGgx)];
    let model = prop_oneof![
        Just(OrenNayarModelDesc::Qualitative),
        Just(OrenNayarModelDesc::Fujii),
        Just(OrenNayarModelDesc::Eon)
    ];
    let oren_nayar = (colour(), model, of(scalar()), of(scalar()), normal_map()).prop_map(
        |(reflectance, model, sigma, roughness, normal_map)| MaterialDesc::OrenNayar {
            reflectance,
            model,
            sigma,
            roughness,
            normal_map,
        },
    );
    let plastic = (colour(), colour(), num(), form, normal_map()).prop_map(
        |(diffuse, specular, shininess, specular_form, normal_map)| MaterialDesc::Plastic {
            diffuse,
            specular,
            shininess,
            specular_form,
            normal_map,
        },
    );
    let cook_torrance =
        (colour(), colour(), scalar(), scalar(), geometry, of(scalar()), of(any::<bool>()), normal_map()).prop_map(
            |(diffuse, specular, roughness, metalness, geometry, diffuse_sigma, multiscatter, normal_map)| {
                MaterialDesc::CookTorrance {
                    diffuse,
                    specular,
                    roughness,
                    metalness,
                    geometry,
                    diffuse_sigma,
                    multiscatter,
                    normal_map,
                }
            },
        );
    let conductor = (
        of(name()),
        of(rgb()),
        of(rgb()),
        of(colour()),
        of(colour()),
        of(scalar()),
        of(scalar()),
        of(scalar()),
        any::<bool>(),
        normal_map(),
    )
        .prop_map(
            |(
                metal,
                eta,
                k,
                base_color,
                specular_color,
                roughness,
                roughness_u,
                roughness_v,
                multiscatter,
                normal_map,
            )| {
                MaterialDesc::Conductor {
                    metal,
                    eta,
                    k,
                    base_color,
                    specular_color,
                    roughness,
                    roughness_u,
                    roughness_v,
                    multiscatter,
                    normal_map,
                }
            },
        );
    let metal_rough = (colour(), scalar(), scalar(), any::<bool>(), normal_map()).prop_map(
        |(base_color, metallic, roughness, multiscatter, normal_map)| MaterialDesc::MetalRough {
            base_color,
            metallic,
            roughness,
            multiscatter,
            normal_map,
        },
    );
    let rough_plastic = (colour(), scalar(), num(), normal_map()).prop_map(|(diffuse, roughness, ior, normal_map)| {
        MaterialDesc::RoughPlastic { diffuse, roughness, ior, normal_map }
    });
    prop_oneof![
        (colour(), normal_map())
            .prop_map(|(reflectance, normal_map)| MaterialDesc::Lambert { reflectance, normal_map }),
        oren_nayar,
        plastic,
        cook_torrance,
        conductor,
        metal_rough,
        rough_plastic,
        (colour(), normal_map()).prop_map(|(reflectance, normal_map)| MaterialDesc::Mirror { reflectance, normal_map }),
        (num(), colour(), normal_map()).prop_map(|(ior, transmittance, normal_map)| MaterialDesc::Glass {
            ior,
            transmittance,
            normal_map
        }),
    ]
    .boxed()
}

fn shape() -> BoxedStrategy<ShapeDesc> {
    prop_oneof![
        (v3(), num()).prop_map(|(center, radius)| ShapeDesc::Sphere { center, radius }),
        (v3(), v3()).prop_map(|(point, normal)| ShapeDesc::Plane { point, normal }),
        (v3(), v3(), v3()).prop_map(|(corner, edge_u, edge_v)| ShapeDesc::Quad { corner, edge_u, edge_v }),
        (v3(), v3(), num()).prop_map(|(center, normal, radius)| ShapeDesc::Disk { center, normal, radius }),
        [v3(), v3(), v3()].prop_map(|vertices| ShapeDesc::Triangle { vertices }),
        (v3(), v3(), num(), any::<bool>()).prop_map(|(p0, p1, radius, flip_normals)| ShapeDesc::Cylinder {
            p0,
            p1,
            radius,
            flip_normals
        }),
    ]
    .boxed()
}

fn light() -> impl Strategy<Value = LightDesc> {
    prop_oneof![
        (v3(), rgb()).prop_map(|(position, intensity)| LightDesc::Point { position, intensity }),
        (v3(), v3(), rgb(), num(), num()).prop_map(|(position, direction, intensity, inner_angle, outer_angle)| {
            LightDesc::Spot { position, direction, intensity, inner_angle, outer_angle }
        }),
        (v3(), rgb()).prop_map(|(direction, irradiance)| LightDesc::Directional { direction, irradiance }),
        (v3(), num(), proptest::option::of(rgb()), proptest::option::of(rgb()), any::<u32>()).prop_map(
            |(center, radius, radiance, power, samples)| LightDesc::Sphere { center, radius, radiance, power, samples }
        ),
        (proptest::option::of(rgb()), proptest::option::of(name()), num(), num()).prop_map(
            |(radiance, file, scale, rotation)| LightDesc::Environment {
                radiance,
                file,
                scale,
                rotation,
                transform: None
            }
        ),
        (v3(), v3(), v3(), proptest::option::of(rgb()), proptest::option::of(rgb()), any::<u32>()).prop_map(
            |(corner, edge_u, edge_v, radiance, power, samples)| LightDesc::Quad {
                corner,
                edge_u,
                edge_v,
                radiance,
                power,
                samples
            }
        ),
    ]
}

fn transform() -> impl Strategy<Value = TransformDesc> {
    (
        proptest::option::of(v3()),
        proptest::option::of((v3(), num()).prop_map(|(axis, degrees)| RotateDesc { axis, degrees })),
        proptest::option::of(v3().prop_map(ScaleDesc)),
        proptest::option::of([
            [num(), num(), num(), num()],
            [num(), num(), num(), num()],
            [num(), num(), num(), num()],
            [num(), num(), num(), num()],
        ]),
    )
        .prop_map(|(translate, rotate, scale, matrix)| TransformDesc { translate, rotate, scale, matrix })
}

fn scene() -> impl Strategy<Value = SceneDesc> {
    (
        (text(), text(), text()),
        render(),
        camera(),
        btree_map(
            name(),
            (material(), proptest::option::of(rgb()), proptest::option::of(any::<bool>()), any::<bool>())
                .prop_map(|(model, emission, two_sided, front)| SceneMaterialDesc {
                    model,
                    emission,
                    two_sided,
                    sides: if front { SidesDesc::Front } else { SidesDesc::Both },
                })
                .boxed(),
            0..4,
        ),
        vec(
            (
                shape(),
                proptest::option::of(name()),
                proptest::option::of(rgb()),
                proptest::option::of(any::<bool>()),
                proptest::option::of(transform()),
            )
                .prop_map(|(shape, material, emission, two_sided, transform)| ObjectDesc {
                    shape,
                    material,
                    emission,
                    two_sided,
                    transform,
                }),
            0..4,
        ),
        vec(light(), 0..4),
    )
        .prop_map(|((title, figure, caption), render, camera, materials, objects, lights)| SceneDesc {
            info: InfoDesc { title, figure, caption },
            render,
            camera,
            materials,
            objects,
            lights,
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn descriptions_written_back_parse_to_themselves(desc in scene()) {
        let toml_text = toml::to_string(&desc).unwrap();
        let from_toml = parse("gen.toml", &toml_text, SceneFormat::Toml);
        prop_assert_eq!(from_toml.as_ref(), Ok(&desc), "through TOML:\n{}", toml_text);
        let json = serde_json::to_string(&desc).unwrap();
        let from_json = parse("gen.json", &json, SceneFormat::Json);
        prop_assert_eq!(from_json.as_ref(), Ok(&desc), "through JSON:\n{}", json);
        // And the scene hash, being of the description, is the same both ways.
        prop_assert_eq!(reflet::scene::content_hash(&from_toml.unwrap()), reflet::scene::content_hash(&desc));
    }
}
