"""cardiocal.motion"""
