# One revolute joint, pure inertia J = 0.05 kg m^2 (gravity along the axis): the closed-form case
# of the optimizer's tests. No friction by default so the Joule optimum is the textbook one.
name: rotor
description: single-joint pure inertia for closed-form tests
urdf: {file: rotor.urdf}
base: fixed
contacts: {}
joints:
  spin: {K_em: 2.0, R: 0.5, u_d: 0.0, u_v: 0.0}
