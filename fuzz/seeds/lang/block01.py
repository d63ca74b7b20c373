# Cart-pole linearised about the upright equilibrium, z = [theta, x, theta_dot, x_dot], v = cart force.
g = 9.81
m_pole = measured_parameters["pole_mass"]
m_cart = measured_parameters["cart_mass"]
l = measured_parameters["pole_half_length"]
A = np.array([[0, 0, 1, 0],
              [0, 0, 0, 1],
              [g * (m_cart + m_pole) / (l * m_cart), 0, 0, 0],
              [-g * m_pole / m_cart, 0, 0, 0]])
B = np.array([[0], [0], [-1 / (l * m_cart)], [1 / m_cart]])
task_model = LinearModel(A=A, B=B, C=np.eye(4), D=np.zeros((4, 1)))
