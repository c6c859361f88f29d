"""Effects: the forces of the world on a plant (water, seabed contact, rig, damping).

Each is a :class:`~uwrctl_pin.plants.effect.PlantEffect`:

* :mod:`.water`: buoyancy, added mass, drag and current from the collision geometry;
* :mod:`.contact`: Hunt-Crossley normal force and regularised Coulomb friction at the feet;
* :mod:`.rig`: the stance rig's passive vertical slider and its load;
* :mod:`.damping`: the joint damping and friction a URDF declares.

Beside them, the surface the feet stand on: :mod:`.terrain` (flat, slope, steps, rough
seabed as one heightfield), :mod:`.terrain_spec` (a terrain from a one-line spec and back)
and :mod:`.terrain_stance` (a robot at rest on a terrain).

Imports legs and plants. See ``docs/design.md``.
"""

from .contact import ContactModel, Seabed, SeabedContact
from .damping import JointDamping
from .rig import RigSlider, stance_rig_leg
from .water import Water, WaterEffect

__all__ = ["ContactModel", "JointDamping", "RigSlider", "Seabed", "SeabedContact", "Water",
           "WaterEffect", "stance_rig_leg"]
