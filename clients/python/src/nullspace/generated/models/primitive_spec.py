from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, Self, TypeVar

from attrs import define as _attrs_define

from ..types import UNSET, Unset

if TYPE_CHECKING:
    from ..models.pose_spec import PoseSpec
    from ..models.shape_cone_paper import ShapeConePaper
    from ..models.shape_cuboid import ShapeCuboid
    from ..models.shape_cylinder import ShapeCylinder
    from ..models.shape_ellipsoid import ShapeEllipsoid
    from ..models.shape_sphere import ShapeSphere
    from ..models.shape_superquadric import ShapeSuperquadric
    from ..models.shape_truncated_cone import ShapeTruncatedCone


T = TypeVar("T", bound="PrimitiveSpec")


@_attrs_define
class PrimitiveSpec:
    """One primitive of an obstacle, at a fixed pose in the obstacle's body frame.

    Attributes:
        shape (ShapeConePaper | ShapeCuboid | ShapeCylinder | ShapeEllipsoid | ShapeSphere | ShapeSuperquadric |
            ShapeTruncatedCone): A primitive shape in its own frame (axis of symmetry z). Lengths in metres.
        offset (PoseSpec | Unset): A pose: position (m) and orientation, in the base frame unless said otherwise.
    """

    shape: (
        ShapeConePaper
        | ShapeCuboid
        | ShapeCylinder
        | ShapeEllipsoid
        | ShapeSphere
        | ShapeSuperquadric
        | ShapeTruncatedCone
    )
    offset: PoseSpec | Unset = UNSET

    def to_dict(self) -> dict[str, Any]:
        from ..models.shape_cone_paper import ShapeConePaper
        from ..models.shape_cuboid import ShapeCuboid
        from ..models.shape_cylinder import ShapeCylinder
        from ..models.shape_ellipsoid import ShapeEllipsoid
        from ..models.shape_sphere import ShapeSphere
        from ..models.shape_superquadric import ShapeSuperquadric

        shape: dict[str, Any]
        if (
            isinstance(self.shape, ShapeSphere)
            or isinstance(self.shape, ShapeEllipsoid)
            or isinstance(self.shape, ShapeCylinder)
            or isinstance(self.shape, ShapeCuboid)
            or isinstance(self.shape, ShapeSuperquadric)
            or isinstance(self.shape, ShapeConePaper)
        ):
            shape = self.shape.to_dict()
        else:
            shape = self.shape.to_dict()

        offset: dict[str, Any] | Unset = UNSET
        if not isinstance(self.offset, Unset):
            offset = self.offset.to_dict()

        field_dict: dict[str, Any] = {}

        field_dict.update(
            {
                "shape": shape,
            }
        )
        if offset is not UNSET:
            field_dict["offset"] = offset

        return field_dict

    @classmethod
    def from_dict(cls, src_dict: Mapping[str, Any]) -> Self:
        from ..models.pose_spec import PoseSpec
        from ..models.shape_cone_paper import ShapeConePaper
        from ..models.shape_cuboid import ShapeCuboid
        from ..models.shape_cylinder import ShapeCylinder
        from ..models.shape_ellipsoid import ShapeEllipsoid
        from ..models.shape_sphere import ShapeSphere
        from ..models.shape_superquadric import ShapeSuperquadric
        from ..models.shape_truncated_cone import ShapeTruncatedCone

        d = dict(src_dict)

        def _parse_shape(
            data: object,
        ) -> (
            ShapeConePaper
            | ShapeCuboid
            | ShapeCylinder
            | ShapeEllipsoid
            | ShapeSphere
            | ShapeSuperquadric
            | ShapeTruncatedCone
        ):
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_shape_spec_shape_sphere = ShapeSphere.from_dict(data)

                return componentsschemas_shape_spec_shape_sphere
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_shape_spec_shape_ellipsoid = ShapeEllipsoid.from_dict(
                    data
                )

                return componentsschemas_shape_spec_shape_ellipsoid
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_shape_spec_shape_cylinder = ShapeCylinder.from_dict(
                    data
                )

                return componentsschemas_shape_spec_shape_cylinder
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_shape_spec_shape_cuboid = ShapeCuboid.from_dict(data)

                return componentsschemas_shape_spec_shape_cuboid
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_shape_spec_shape_superquadric = (
                    ShapeSuperquadric.from_dict(data)
                )

                return componentsschemas_shape_spec_shape_superquadric
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            try:
                if not isinstance(data, dict):
                    raise TypeError()
                componentsschemas_shape_spec_shape_cone_paper = (
                    ShapeConePaper.from_dict(data)
                )

                return componentsschemas_shape_spec_shape_cone_paper
            except (TypeError, ValueError, AttributeError, KeyError):
                pass
            if not isinstance(data, dict):
                raise TypeError()
            componentsschemas_shape_spec_shape_truncated_cone = (
                ShapeTruncatedCone.from_dict(data)
            )

            return componentsschemas_shape_spec_shape_truncated_cone

        shape = _parse_shape(d.pop("shape"))

        _offset = d.pop("offset", UNSET)
        offset: PoseSpec | Unset
        if isinstance(_offset, Unset):
            offset = UNSET
        else:
            offset = PoseSpec.from_dict(_offset)

        primitive_spec = cls(
            shape=shape,
            offset=offset,
        )

        return primitive_spec
