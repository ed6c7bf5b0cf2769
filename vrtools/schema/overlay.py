"""What the V-Ray scene guide says and the generated facts do not: hand-written, checked by tests
(every plugin and parameter named here must exist in the spec file).

Sources: ../shared/reference/vray-scenes-guide.md (section numbers in the comments). Where an
entry is our own inference rather than the guide's words, the reason says so.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Deprecation:
    """A plugin that should not be used, and what to use instead."""

    reason: str
    instead: str


#: Plugins the guide tells users not to create (5., 6.2, 3.).
DEPRECATED_PLUGINS: dict[str, Deprecation] = {
    "LightAmbient": Deprecation("ambient lighting is a fake effect (guide 3.)",
                                "real lights with GI enabled"),
    "LightAmbientMax": Deprecation("ambient lighting is a fake effect (guide 3.)",
                                   "real lights with GI enabled"),
    "MtlDiffuse": Deprecation("kept only for compatibility (guide 5.)", "BRDFDiffuse -> MtlSingleBRDF"),
    "MtlBump": Deprecation("a Mtl-as-BRDF shortcut kept for compatibility (our reading of guide 5.)",
                           "BRDFBump -> MtlSingleBRDF"),
    "MtlDoubleSided": Deprecation("a Mtl-as-BRDF shortcut kept for compatibility (our reading of guide 5.)",
                                  "Mtl2Sided"),
    "MtlLayeredBRDF": Deprecation("a Mtl-as-BRDF shortcut kept for compatibility (our reading of guide 5.)",
                                  "BRDFLayered -> MtlSingleBRDF"),
    "SettingsImageFilter": Deprecation("deprecated (guide 6.2)",
                                       "one image filter plugin such as FilterLanczos or FilterArea"),
}
#: Plugin names ending with this are Asgvis leftovers and "can be ignored" (guide 5.).
DEPRECATED_SUFFIX = "ASGVIS"
DEPRECATED_SUFFIX_REASON = Deprecation("plugins ending in ASGVIS are legacy and can be ignored (guide 5.)",
                                       "the plugin of the same role without the suffix")


@dataclass(frozen=True)
class BadValue:
    """A parameter value the guide advises against."""

    plugin: str
    param: str
    value: int
    reason: str


#: Enum values the guide calls not recommended or deprecated (6.2, 6.4).
DEPRECATED_VALUES: list[BadValue] = [
    BadValue("SettingsImageSampler", "type", 0, "the fixed image sampler is not recommended (guide 6.2)"),
    BadValue("SettingsImageSampler", "type", 2, "the adaptive subdivision image sampler is deprecated (guide 6.2)"),
    BadValue("SettingsGI", "primary_engine", 1, "photon map GI is not recommended (guide 6.4)"),
    BadValue("SettingsGI", "secondary_engine", 1, "photon map GI is not recommended (guide 6.4)"),
]


@dataclass(frozen=True)
class Recommendation:
    """A value (or inclusive range) the guide recommends instead of the plugin default."""

    plugin: str
    param: str
    value: float | None = None
    low: float | None = None
    high: float | None = None
    why: str = ""

    def accepts(self, v: float) -> bool:
        if self.value is not None:
            return abs(float(v) - self.value) <= 1e-6 * max(1.0, abs(self.value))
        return (self.low is None or v >= self.low) and (self.high is None or v <= self.high)

    def describe(self) -> str:
        if self.value is not None:
            return f"{self.value:g}"
        if self.low is not None and self.high is not None:
            return f"{self.low:g} to {self.high:g}"
        return f"at least {self.low:g}" if self.low is not None else f"at most {self.high:g}"


_CM = "guide 6.8: values for new scenes (linear workflow)"
#: Recommended values (6.2, 6.3, 6.4, 6.8, 6.11, 6.9, 5.).
RECOMMENDED: list[Recommendation] = [
    Recommendation("SettingsColorMapping", "type", 6, why=_CM + "; 6 is Reinhard"),
    Recommendation("SettingsColorMapping", "dark_mult", 1, why=_CM),
    Recommendation("SettingsColorMapping", "bright_mult", 1, why=_CM),
    Recommendation("SettingsColorMapping", "gamma", 2.2, why=_CM + "; close to sRGB"),
    Recommendation("SettingsColorMapping", "subpixel_mapping", 0, why=_CM),
    Recommendation("SettingsColorMapping", "clamp_output", 0, why=_CM),
    Recommendation("SettingsColorMapping", "clamp_level", 1, why=_CM),
    Recommendation("SettingsColorMapping", "adaptation_only", 2, why=_CM + "; 2 applies only the color mapping"),
    Recommendation("SettingsColorMapping", "linearWorkflow", 0, why=_CM + "; 1 exists only for legacy scenes"),
    Recommendation("SettingsImageSampler", "min_shade_rate", low=6, high=8, why="guide 6.2"),
    Recommendation("SettingsImageSampler", "dmc_minSubdivs", high=1, why="guide 6.2: keep at 1 to avoid unnecessary sampling"),
    Recommendation("SettingsImageSampler", "progressive_minSubdivs", 1, why="guide 6.2"),
    Recommendation("SettingsImageSampler", "progressive_maxSubdivs", low=60, high=100, why="guide 6.2"),
    Recommendation("SettingsImageSampler", "progressive_threshold", low=0.001, why="guide 6.2: don't go below 0.001"),
    Recommendation("SettingsDMCSampler", "use_local_subdivs", 0, why="guide 6.3: use only the global subdivs"),
    Recommendation("SettingsGI", "on", 1, why="guide 6.4: any photorealistic render needs GI"),
    Recommendation("SettingsRaycaster", "embreeUse", 1, why="guide 6.11: faster ray tracing"),
    Recommendation("BRDFVRayMtl", "fresnel", 1, why="guide 5.: Fresnel reflections are a must for plausible materials"),
]

#: Units of angle-like parameters (guide 2., 6.7, 6.9, A.1). Anything not listed is unitless or in
#: scene units.
UNITS: dict[tuple[str, str], str] = {
    ("RenderView", "fov"): "radians",
    ("SettingsCamera", "fov"): "radians",
    ("CameraPhysical", "fov"): "radians",
    ("SettingsCamera", "height"): "degrees",
    ("LightSpot", "coneAngle"): "radians",
    ("LightSpot", "penumbraAngle"): "radians",
    ("SettingsUnitsInfo", "meters_scale"): "meters per scene unit",
    ("SettingsUnitsInfo", "seconds_scale"): "seconds per frame",
    ("SettingsCameraDof", "aperture"): "scene units",
    ("SettingsCameraDof", "focal_dist"): "scene units",
    ("LightRectangle", "u_size"): "scene units",
    ("LightRectangle", "v_size"): "scene units",
    ("LightSphere", "radius"): "scene units",
    ("SettingsOptions", "ray_bias"): "scene units",
}

#: Settings plugins of which a scene holds one instance (guide 1.2, 6.). RenderView and
#: SettingsCamera are left out: extra ones exist for camera projection with dont_affect_settings.
SINGLETONS: frozenset[str] = frozenset({
    "CameraPhysical", "SettingsCameraDof", "SettingsCaustics", "SettingsColorMapping", "SettingsDMCGI",
    "SettingsDMCSampler", "SettingsDefaultDisplacement", "SettingsEXR", "SettingsEnvironment", "SettingsGI",
    "SettingsImageSampler", "SettingsIrradianceMap", "SettingsJPEG", "SettingsLightCache",
    "SettingsMotionBlur", "SettingsOptions", "SettingsOutput", "SettingsPNG", "SettingsRTEngine",
    "SettingsRaycaster", "SettingsRegionsGenerator", "SettingsRenderChannels", "SettingsSGI", "SettingsTGA",
    "SettingsTIFF", "SettingsUnitsInfo", "SettingsVFB", "VRayStereoscopicSettings", "SettingsLightLinker",
    "SettingsCurrentFrame", "SettingsLightTree", "SettingsTextureCache",
})

#: Plugin kinds beyond the facts' coarse categories. A kind is a set of categories and/or types.
GEOMETRY_SOURCES = frozenset({
    "GeomStaticMesh", "GeomStaticSmoothedMesh", "GeomDisplacedMesh", "GeomMeshFile", "GeomStaticNURBS",
    "GeomHair", "GeomMayaHair", "GeomParticleSystem", "Instancer2", "GeomInstancer", "GeomBox", "GeomSphere",
    "GeomPlane", "GeomInfinitePlane", "GeomBifrost", "GeomMetaballSystem", "GeomImagePlane", "GeomMeshLoader",
    "GeomMeshLoader1", "GeomMeshTest", "GeomLocalRayserver", "GeomEnmesh", "GeomGaussians", "VRayClipper",
    "VRayPgYeti", "PhxShaderSimGeom", "PhxShaderSimMesh", "PhxShaderFoam", "VDBVolume", "VRayDecal",
    "EnvFogMeshGizmo",
})


@dataclass(frozen=True)
class Accepts:
    """What a plugin-reference parameter may point at: categories and/or exact plugin types."""

    categories: frozenset[str] = frozenset()
    types: frozenset[str] = frozenset()
    what: str = ""


_GEOM = Accepts(types=GEOMETRY_SOURCES, what="a geometry source (GeomStaticMesh, GeomMeshFile, ...)")
_MTL = Accepts(categories=frozenset({"MATERIAL"}), what="a material (Mtl*)")
_MTL_OR_BRDF = Accepts(categories=frozenset({"MATERIAL", "BRDF"}), what="a material or BRDF")
_BRDF = Accepts(categories=frozenset({"BRDF", "MATERIAL"}), what="a BRDF")

#: (plugin type, parameter) -> accepted kinds (guide 4.1, 4.2, 5., A.1).
ACCEPTS: dict[tuple[str, str], Accepts] = {
    ("Node", "geometry"): _GEOM,
    ("Node", "material"): _MTL,
    ("MtlSingleBRDF", "brdf"): _MTL_OR_BRDF,
    ("Mtl2Sided", "front"): _MTL,
    ("Mtl2Sided", "back"): _MTL,
    ("MtlMulti", "mtls_list"): _MTL,
    ("BRDFLayered", "brdfs"): _BRDF,
    ("BRDFBump", "base_brdf"): _BRDF,
    ("GeomStaticSmoothedMesh", "mesh"): _GEOM,
    ("GeomDisplacedMesh", "mesh"): _GEOM,
    ("LightMesh", "geometry"): _GEOM,
    ("GeomMeshFile", "reference_mesh"): _GEOM,
    ("TexBitmap", "bitmap"): Accepts(types=frozenset({"BitmapBuffer", "RawBitmapBuffer"}),
                                     what="a BitmapBuffer or RawBitmapBuffer"),
    ("TexSky", "sun"): Accepts(types=frozenset({"SunLight"}), what="a SunLight"),
    ("Node", "lights"): Accepts(categories=frozenset({"LIGHT"}), what="a light"),
}
#: A parameter whose name contains this takes a UVW generator (a naming rule the facts follow).
UVWGEN_PARAM_MARK = "uvwgen"
UVWGEN = Accepts(categories=frozenset({"UVWGEN"}), what="a UVW generator (UVWGen*)")

#: String parameters that name input files (for asset listing and missing-file checks).
FILE_PARAMS: frozenset[tuple[str, str]] = frozenset({
    ("BitmapBuffer", "file"), ("GeomMeshFile", "file"), ("LightIES", "ies_file"), ("TexPtex", "ptex_file"),
    ("VRayScene", "filepath"), ("TexOCIO", "config_file"), ("MtlOSL", "shader_file"), ("TexOSL", "shader_file"),
    ("MtlGLSL", "shader_file"), ("MtlVRmat", "filename"),
    ("SettingsIrradianceMap", "file"), ("SettingsLightCache", "file"),
    ("SettingsCaustics", "file"), ("PhxShaderCache", "cache_path"),
    ("VRayStereoscopicSettings", "shademap_file"), ("CameraPhysical", "lens_file"),
})


# ---- corrections to the facts, found on V-Ray's own exports (each has a test) -------------------

#: Parameters the facts lack although the guide documents them: (plugin, param) -> spec fields.
EXTRA_PARAMS: dict[tuple[str, str], dict[str, object]] = {
    # guide 6.8.2: "gamma and color_space ... color_space=1 ... When color_space=2, sRGB decoding"
    ("BitmapBuffer", "color_space"): {
        "type": "ENUM", "default": 1,
        "enum": [[0, "linear"], [1, "gamma corrected (uses gamma)"], [2, "sRGB"]]},
}

#: Plugin types real V-Ray exports contain that the facts do not list: name -> (category, note).
#: Their parameters are not known, so they are not checked.
LEGACY_PLUGINS: dict[str, tuple[str, str]] = {
    "SettingsPhotonMap": ("SETTINGS", "photon map settings written by V-Ray 2 and 3 exporters"),
}

#: Parameters that V-Ray's own exporters write (V-Ray 2 to 5) and the facts do not list. They are
#: reported as not in the facts (info, VR108), never as unknown, and never removed by a fix: V-Ray 5
#: still writes ``SettingsRTEngine.enable_mask`` and ``SettingsDMCSampler.div_shade_subdivs``.
EXPORTER_PARAMS: frozenset[tuple[str, str]] = frozenset({
    ("SettingsImageSampler", "dmc_show_samples"), ("SettingsImageSampler", "subdivision_show_samples"),
    ("SunLight", "shadow_color_tex"), ("SettingsRTEngine", "enable_mask"),
    ("SettingsDMCSampler", "div_shade_subdivs"), ("SettingsIrradianceMap", "blur_gi"),
    ("SettingsVFB", "bloom_on"), ("SettingsVFB", "bloom_fill_edges"), ("SettingsVFB", "bloom_size"),
    ("SettingsVFB", "bloom_shape"), ("SettingsVFB", "bloom_mode"), ("SettingsVFB", "bloom_mask_intensity_on"),
    ("SettingsVFB", "bloom_mask_objid_on"), ("SettingsVFB", "bloom_mask_objid"),
    ("SettingsVFB", "bloom_mask_mtlid_on"), ("SettingsVFB", "bloom_mask_mtlid"),
    ("SettingsVFB", "glare_fill_edges"), ("SettingsVFB", "glare_mask_intensity_on"),
    ("SettingsVFB", "glare_mask_objid_on"), ("SettingsVFB", "glare_mask_objid"),
    ("SettingsVFB", "glare_mask_mtlid_on"), ("SettingsVFB", "glare_mask_mtlid"),
})

#: Special values outside a parameter's range that mean something: (plugin, param) -> {value: meaning}.
SENTINELS: dict[tuple[str, str], dict[float, str]] = {
    # every V-Ray for Maya and 3.25 export in the corpus writes SettingsCamera fov=-1
    ("SettingsCamera", "fov"): {-1: "take the field of view from RenderView"},
}
