"""The values the thesis publishes (Dang 2018), typed once; every table, report and script compares against these."""

__all__ = ["TABLE_3_1", "TABLE_4_1", "TABLE_4_2", "FIG_3_4_OPTIMA_DEG", "THESIS"]

#: Table 3.1: POD modelling error Ē [%] by number of modes.
TABLE_3_1 = {1: 2.57, 2: 0.18, 3: 0.16, 4: 0.07}
#: Table 4.1: estimation error Ē [%] of the circle robot at times [s].
TABLE_4_1 = {0.0: 3.53, 1.25: 0.90, 2.5: 1.02, 3.75: 1.03, 5.0: 1.02}
#: Table 4.2: estimation error Ē [%] of the Joukowski robot at times [s].
TABLE_4_2 = {0.0: 26.9, 0.5: 1.0, 1.0: 0.94, 1.5: 0.94, 2.0: 1.15, 2.5: 1.15, 3.0: 3.44, 3.5: 2.86, 4.0: 0.87, 4.5: 0.98, 5.0: 1.02}
#: Sec. 3.3 / Fig. 3.4: optimal symmetric sensor angles (gamma_1, gamma_2) [deg] by index.
FIG_3_4_OPTIMA_DEG = {"I1": (160.21, 159.39), "I2": (168.15, 153.42), "I3": (169.04, 168.15)}

#: All of them by name.
THESIS = {"table_3_1": TABLE_3_1, "table_4_1": TABLE_4_1, "table_4_2": TABLE_4_2, "fig_3_4": FIG_3_4_OPTIMA_DEG}
