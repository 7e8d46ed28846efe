# The dissertation's 9-DOF model (eq. 3.35) with its parameters as printed.
# Masses and springs: Tables 6.4 and 6.5. The geometry (a, d, e, f), the pitch inertia
# I2 and the ground (k0, m0) are printed nowhere; they are recovered here from the
# entries of the dynamic matrix A.3 (Appendix A), which was evaluated with them.
# See docs/truck_model.md for the inconsistencies of A.3 itself.
name: dissertation 9-DOF, parameters as printed
m0_rear_kg: 8.0e5
m0_front_kg: 4.066e5
m1_body_kg: 54431.0
m2_chassis_kg: 116707.0
m3_rear_unsprung_kg: 34607.32
m4_front_unsprung_kg: 17303.66
m5_cab_kg: 2772.72
m6_seat_kg: 15.97
i2_chassis_pitch_kg_m2: 2.70e5
k0_ground_n_per_m: 2.4e6
c0_ground_ns_per_m: 0.0
k1_body_n_per_m: 2.15e6
c1_body_ns_per_m: 2.737e5
k2r_rear_suspension_n_per_m: 1.927e7
c2r_rear_suspension_ns_per_m: 1.596e6
k2f_front_suspension_n_per_m: 1.327e7
c2f_front_suspension_ns_per_m: 1.224e6
k3r_rear_tires_n_per_m: 8.945e4
c3r_rear_tires_ns_per_m: 0.0
k3f_front_tires_n_per_m: 8.945e4
c3f_front_tires_ns_per_m: 0.0
k4_cab_n_per_m: 1.1e5
c4_cab_ns_per_m: 1.4e4
k5_seat_n_per_m: 3403.0
c5_seat_ns_per_m: 1329.0
a_body_offset_m: 0.0294
d_rear_axle_offset_m: 2.658
e_front_axle_offset_m: 3.246
f_cab_offset_m: 0.79
sources:
  name: "project label"
  m0_rear_kg: "A.3 row 7: k3r/m0 = 0.11181 with k3r = 8.945e4 N/m"
  m0_front_kg: "A.3 row 8: k3f/m0 = 0.22 with k3f = 8.945e4 N/m (printed to two digits)"
  m1_body_kg: "Table 6.4 (body 54,431 kg)"
  m2_chassis_kg: "Table 6.4 (sprung mass 116,707 kg, a separate mass m2 in eq. 3.35)"
  m3_rear_unsprung_kg: "Table 6.4 tire/wheel assembly x 4 (A.3 row 3 divides by 2 m4 = 34,607 kg)"
  m4_front_unsprung_kg: "Table 6.4 tire/wheel assembly x 2 (A.3 row 4: k2f/m4 = 766.88)"
  m5_cab_kg: "Table 6.4 (cabin 2,772.72 kg; A.3 row 5 is not consistent with it, docs/truck_model.md)"
  m6_seat_kg: "Table 6.4 (seat 15.97 kg; A.3 row 6 implies 345 kg, docs/truck_model.md)"
  i2_chassis_pitch_kg_m2: "A.3 row 9: d k2r/I2 = 190, e k2f/I2 = 159.6 and G*/I2 = 1024 all give 2.70e5 kg m^2"
  k0_ground_n_per_m: "A.3 rows 7-8: (k0 + k3)/m0 = 3.11 and 6.22 give 2.40e6 and 2.44e6 N/m"
  c0_ground_ns_per_m: "not given anywhere in the dissertation; zero"
  k1_body_n_per_m: "Table 6.5 (K1)"
  c1_body_ns_per_m: "Table 6.5 (C1)"
  k2r_rear_suspension_n_per_m: "Table 6.5 (K2r)"
  c2r_rear_suspension_ns_per_m: "Table 6.5 (C2r)"
  k2f_front_suspension_n_per_m: "Table 6.5 (K2f)"
  c2f_front_suspension_ns_per_m: "Table 6.5 (C2f)"
  k3r_rear_tires_n_per_m: "Table 6.5 (K3r)"
  c3r_rear_tires_ns_per_m: "Table 6.5 (C3r ~ 0)"
  k3f_front_tires_n_per_m: "Table 6.5 (K3f)"
  c3f_front_tires_ns_per_m: "Table 6.5 (C3f ~ 0)"
  k4_cab_n_per_m: "Table 6.5 (K4)"
  c4_cab_ns_per_m: "Table 6.5 (C4)"
  k5_seat_n_per_m: "Table 6.5 (K5, Trangsrud et al. 2004)"
  c5_seat_ns_per_m: "Table 6.5 (C5)"
  a_body_offset_m: "A.3 row 9: a k1/I2 = 0.234 (row 1 gives the same magnitude with the opposite sign)"
  d_rear_axle_offset_m: "A.3 row 3: d k2r/(2 m4) = 1480 (d + e = 5.904 m, the wheelbase of Table 6.1)"
  e_front_axle_offset_m: "A.3 row 4: e k2f/m4 = 2489.32"
  f_cab_offset_m: "A.3 row 9: f k4/I2 = 0.322 (row 5 gives 0.81 m with the Table 6.4 cab mass)"
