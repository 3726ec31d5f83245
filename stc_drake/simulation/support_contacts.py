"""What the ground does to the robot, support by support, read from the plant's contact results.

Normal forces (N) per support polygon vertex, the centre of pressure (m) in the trunk frame,
the trunk's tilt from the vertical (rad) and each wheel's slip speed over the ground (m/s).
"""

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import InputPort, LeafSystem, OutputPort, ValueProducer

from stc_drake.geometry.differential_drive import WHEEL_COUNT


class SupportContacts(LeafSystem):
    """What the ground does to the robot, support by support.

    Inputs: the plant's `contact_results` and `plant_state`. `support_geometries`
    lists, per support polygon vertex, the collision geometry that touches the
    ground there. Outputs: `normal_forces` (N, one per support, in the polygon's
    order), `centre_of_pressure` of all ground contact forces (x, y) in the
    trunk frame (m; the trunk origin while nothing touches), `tilt`: the
    angle between the trunk's z axis and the vertical (rad), and `wheel_slip`:
    per wheel, left then right, the speed (m/s) at which its contact point
    slides over the ground (the largest of its contacts'; 0 off the ground).

    Args:
        robot: The RobotModel of the plant.
        support_geometries: Per support polygon vertex, the GeometryId of the collision geometry
            that touches the ground there.
        wheel_geometries: Per wheel, left then right, the GeometryIds of its collision geometries.

    .. pydrake_system::

        name: SupportContacts
        input_ports:
        - contact_results
        - plant_state
        output_ports:
        - normal_forces
        - centre_of_pressure
        - tilt
        - wheel_slip
    """

    def __init__(self, robot, support_geometries: list, wheel_geometries: list):
        super().__init__()
        self._robot = robot
        self._supports = {geometry: i for i, geometry in enumerate(support_geometries)}
        self._wheels = {geometry: j for j, geometries in enumerate(wheel_geometries) for geometry in geometries}
        plant = robot.plant
        self._positions = plant.num_positions()
        self._trunk = robot.base_body.floating_positions_start()
        self._contacts_input = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._state_input = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self._summary_cache = self.DeclareCacheEntry(
            "contact summary", ValueProducer(allocate=lambda: AbstractValue.Make(np.zeros(0)),
                                             calc=self._calc_summary),
            {self._contacts_input.ticket()})
        ne = len(support_geometries)
        self.DeclareVectorOutputPort("normal_forces", ne, self._calc_normal_forces, {self._summary_cache.ticket()})
        self.DeclareVectorOutputPort("centre_of_pressure", 2, self._calc_centre_of_pressure,
                                     {self._summary_cache.ticket(), self._state_input.ticket()})
        self.DeclareVectorOutputPort("tilt", 1, self._calc_tilt, {self._state_input.ticket()})
        self.DeclareVectorOutputPort("wheel_slip", WHEEL_COUNT, self._calc_wheel_slip,
                                     {self._contacts_input.ticket()})

    def get_contact_results_input_port(self) -> InputPort:
        return self._contacts_input

    def get_plant_state_input_port(self) -> InputPort:
        return self._state_input

    def get_normal_forces_output_port(self) -> OutputPort:
        return self.GetOutputPort("normal_forces")

    def get_centre_of_pressure_output_port(self) -> OutputPort:
        return self.GetOutputPort("centre_of_pressure")

    def get_tilt_output_port(self) -> OutputPort:
        return self.GetOutputPort("tilt")

    def get_wheel_slip_output_port(self) -> OutputPort:
        return self.GetOutputPort("wheel_slip")

    def _calc_wheel_slip(self, context, output):
        results = self._contacts_input.Eval(context)
        slip = np.zeros(WHEEL_COUNT)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            wheel = self._wheels.get(pair.id_A, self._wheels.get(pair.id_B))
            if wheel is not None:
                slip[wheel] = max(slip[wheel], info.slip_speed())
        output.SetFromVector(slip)

    def _calc_summary(self, context, value):
        """[normal force per support (N); total normal force (N); Σ f_n p (N·m, world)]."""
        results = self._contacts_input.Eval(context)
        forces, total, moment = np.zeros(len(self._supports)), 0.0, np.zeros(3)
        for i in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(i)
            pair = info.point_pair()
            normal = abs(float(info.contact_force() @ pair.nhat_BA_W))
            support = self._supports.get(pair.id_A, self._supports.get(pair.id_B))
            if support is not None:
                forces[support] += normal
            total += normal
            moment += normal * info.contact_point()
        value.set_value(np.concatenate([forces, [total], moment]))

    def _calc_normal_forces(self, context, output):
        output.SetFromVector(self._summary_cache.Eval(context)[:len(self._supports)])

    def _calc_centre_of_pressure(self, context, output):
        summary = self._summary_cache.Eval(context)
        total, moment = summary[len(self._supports)], summary[len(self._supports) + 1:]
        if total <= 0.0:
            output.SetFromVector(np.zeros(2))
            return
        positions = self._state_input.Eval(context)[:self._positions]
        X_WT = self._robot.trunk_pose_from_plant(positions)
        output.SetFromVector((X_WT.inverse() @ (moment / total))[:2])

    def _calc_tilt(self, context, output):
        output.SetAtIndex(0, self._robot.trunk_tilt_from_plant(self._state_input.Eval(context)[:self._positions]))
